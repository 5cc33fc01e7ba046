#include "methods/motion/corpus_captions.h"

#include <algorithm>
#include <set>

namespace rfb::motion::corpus {
namespace {

struct Subject {
  const char* phrase;
  const char* possessive;
};

const std::vector<Subject>& Subjects() {
  static const std::vector<Subject> subjects = {
      {"a person", "his"},     {"a person", "their"},  {"the person", "his"},   {"the person", "her"},
      {"a man", "his"},        {"the man", "his"},     {"a woman", "her"},      {"the woman", "her"},
      {"someone", "their"},    {"someone", "his"},     {"a human", "their"},    {"a figure", "its"},
      {"the figure", "their"}, {"an individual", "their"}, {"a guy", "his"},    {"a lady", "her"},
      {"a character", "their"}, {"somebody", "his"}};
  return subjects;
}

std::string NumberWord(int n) {
  static const char* words[] = {"one", "two", "three", "four", "five", "six", "seven", "eight"};
  if (n >= 1 && n <= 8) return words[n - 1];
  return "several";
}

std::string TimesPhrase(int n) {
  if (n == 1) return "once";
  if (n == 2) return "twice";
  return NumberWord(n) + " times";
}

std::string Plural(int n, const std::string& singular, const std::string& plural) {
  return n == 1 ? "a " + singular : NumberWord(n) + " " + plural;
}

const char* SideWord(Side side) { return side == kLeft ? "left" : "right"; }
const char* OtherSideWord(Side side) { return side == kLeft ? "right" : "left"; }
const char* DirectionSide(Direction d) { return d == Direction::kLeft ? "left" : "right"; }

void Replace(std::string& text, const std::string& key, const std::string& value) {
  for (size_t at = text.find(key); at != std::string::npos; at = text.find(key, at + value.size())) {
    text.replace(at, key.size(), value);
  }
}

// Adverbs that fit how fast or how big an action is (empty when nothing stands out).
std::vector<std::string> TempoAdverbs(const ActionSpec& a) {
  if (a.tempo > 1.15) return {"quickly", "rapidly", "fast", "briskly", "energetically"};
  if (a.tempo < 0.85) return {"slowly", "calmly", "gently", "steadily", "carefully"};
  return {};
}

std::vector<std::string> SpeedAdverbs(const ActionSpec& a) {
  if (a.family == Family::kWalk) {
    if (a.speed < 1.0) return {"slowly", "casually", "calmly"};
    if (a.speed > 1.4) return {"quickly", "briskly", "fast"};
    return {"steadily"};
  }
  if (a.family == Family::kRun) return a.speed > 3.6 ? std::vector<std::string>{"fast", "quickly", "rapidly"}
                                                      : std::vector<std::string>{"steadily"};
  return {"lightly", "steadily"};
}

std::vector<std::string> PaceAdjectives(const ActionSpec& a) {
  if (a.speed < 1.0) return {"slow", "leisurely", "relaxed", "casual"};
  if (a.speed > 1.4) return {"quick", "brisk", "fast"};
  return {"steady", "normal", "moderate"};
}

std::vector<std::string> Locomotion(const ActionSpec& a, Rng& rng) {
  const int n = a.count;
  const std::string steps = NumberWord(n);
  std::vector<std::string> out;
  const bool sideways = a.direction == Direction::kLeft || a.direction == Direction::kRight;
  const std::string side = sideways ? DirectionSide(a.direction) : "";
  const std::string side_noun = side + "|NOUN";
  if (a.family == Family::kWalk) {
    if (a.direction == Direction::kForward) {
      out = {"^walk forward", "^walk straight ahead", "^walk forwards", "^take " + steps + " steps forward",
             "^walk ahead", "^stride forward", "^head forward", "^advance " + std::string(a.count > 6 ? "a long way" : "a few steps"), "^move forward at a " + rng.Pick(PaceAdjectives(a)) + " pace",
             "^walk " + rng.Pick(SpeedAdverbs(a)) + " forward", "^walk forward in a straight line"};
      if (a.speed < 1.0) {
        out.push_back("^stroll forward");
        out.push_back("^amble forward");
      }
      if (a.speed > 1.4) out.push_back("^walk briskly ahead");
    } else if (a.direction == Direction::kBackward) {
      out = {"^walk backward", "^walk backwards", "^take " + steps + " steps backward", "^move backward",
             "^step back " + TimesPhrase(n), "^walk back slowly", "^back away", "^retreat backward", "^back up " + TimesPhrase(n) + " carefully"};
    } else {
      out = {"^walk sideways to the " + side_noun, "^walk to the " + side_noun + " sideways",
             "^step sideways to the " + side_noun, "^sidestep to the " + side_noun,
             "^shuffle sideways to " + std::string("{pos} ") + side, "^move to the " + side_noun + " with side steps"};
    }
  } else if (a.family == Family::kJog) {
    if (a.direction == Direction::kForward) {
      out = {"^jog forward", "^jog straight ahead", "^jog ahead", "^trot forward", "^run at an easy pace", "^jog forward at a steady pace", "^go for a short jog|NOUN",
             "^run forward slowly", "^jog " + rng.Pick(SpeedAdverbs(a)) + " forward"};
    } else if (a.direction == Direction::kBackward) {
      out = {"^jog backward", "^jog backwards", "^run backward slowly", "^jog back"};
    } else {
      out = {"^jog sideways to the " + side_noun, "^shuffle quickly to the " + side_noun,
             "^jog to the " + side_noun + " with side steps", "^shuffle sideways to the " + side_noun};
    }
  } else {
    if (a.direction == Direction::kForward) {
      out = {"^run forward", "^run straight ahead", "^run ahead", "^run forward " + rng.Pick(SpeedAdverbs(a)),
             "^dash forward", "^run forwards", "^race forward", "^hurry forward", "^rush ahead"};
      if (a.speed > 3.6) out.push_back("^sprint forward");
    } else if (a.direction == Direction::kBackward) {
      out = {"^run backward", "^run backwards", "^run back", "^run backward quickly"};
    } else {
      out = {"^run sideways to the " + side_noun, "^shuffle fast to the " + side_noun,
             "^run to the " + side_noun + " sideways", "^move quickly sideways to the " + side_noun};
    }
  }
  return out;
}

std::vector<std::string> Templates(const ActionSpec& a, Rng& rng) {
  const std::string side = SideWord(a.side);
  const std::string other = OtherSideWord(a.side);
  const int n = a.count;
  const std::string times = TimesPhrase(n);
  const std::string dir = a.direction == Direction::kRight ? "right" : "left";
  const std::vector<std::string> tempo = TempoAdverbs(a);
  auto with_tempo = [&](const std::string& t) { return tempo.empty() ? t : t + " " + rng.Pick(tempo); };
  switch (a.family) {
    case Family::kWalk:
    case Family::kJog:
    case Family::kRun: return Locomotion(a, rng);
    case Family::kSideStep:
      return {"^take " + Plural(n, "step", "steps") + " to the " + dir + "|NOUN",
              "^step to the " + dir + "|NOUN " + times, "^sidestep to the " + dir + "|NOUN",
              "^take " + Plural(n, "side step", "side steps") + " to the " + dir + "|NOUN", "^slide to the " + dir + "|NOUN with " + Plural(n, "step", "steps"),
              "^step sideways to the " + dir + "|NOUN and ^bring {pos} feet together",
              "^shift to the " + dir + "|NOUN with " + Plural(n, "small step", "small steps")};
    case Family::kTurn: {
      std::vector<std::string> out;
      if (a.angle_deg < 135) {
        out = {"^turn " + dir + "|ADV", "^turn to the " + dir + "|NOUN", "^turn ninety degrees to the " + dir + "|NOUN",
               "^make a quarter turn to the " + dir + "|NOUN", "^pivot to the " + dir + "|NOUN", "^swivel to the " + dir + "|NOUN",
               "^rotate {pos} body to the " + dir + "|NOUN"};
      } else if (a.angle_deg < 270) {
        out = {"^turn around", "^turn around to the " + dir + "|NOUN", "^turn to|PART face|VERB the other way",
               "^make a half turn", "^turn back the other way", "^spin around to the " + dir + "|NOUN"};
      } else {
        out = {"^turn all the way around", "^make a full turn", "^spin around in a full circle",
               "^turn in a full circle to the " + dir + "|NOUN"};
      }
      return out;
    }
    case Family::kWalkCircle: {
      const std::string wise = a.direction == Direction::kLeft ? "counterclockwise" : "clockwise";
      if (a.angle_deg < 270) {
        return {"^walk in a half circle", "^walk half a circle to the " + dir + "|NOUN",
                "^walk around in a half circle",
                "^curve to the " + dir + "|NOUN while ~walk"};
      }
      return {"^walk in a circle", "^walk in a " + wise + " circle", "^walk around in a circle",
              "^walk in a big circle", "^circle around to the " + dir + "|NOUN", "^walk around a circular path", "^walk a full circle " + wise + "|ADV"};
    }
    case Family::kMarch:
      return {"^march in place", "^march on the spot", "^march in place like a soldier", "^stomp in place",
              with_tempo("^march in place"), "^lift {pos} knees high and ^march in place",
              "^march without ~move forward"};
    case Family::kSquat:
      if (n == 1) {
        return {"^squat down and ^stand back up", "^do a squat", "^squat", "^bend {pos} knees into a squat",
                "^lower {pos} body into a " + std::string(a.amplitude > 1.15 ? "deep" : "full") + " squat",
                "^crouch down and ^rise again", "^drop into a squat", "^lower and ^raise {pos} hips"};
      }
      return {"^do " + NumberWord(n) + " squats", "^squat " + times, "^squat down and up " + times,
              "^perform " + NumberWord(n) + " squats", with_tempo("^do squats"), "^bend {pos} knees " + times};
    case Family::kLunge:
      if (a.variant == 1 && n > 1) {
        return {"^do " + NumberWord(n) + " lunges", "^lunge forward " + times + " with alternating legs",
                "^perform " + NumberWord(n) + " lunges", "^step into lunges " + times};
      }
      return {"^lunge forward with {pos} " + side + " leg", "^step forward into a lunge with {pos} " + side + " leg",
              n == 1 ? "^do a lunge" : "^do " + NumberWord(n) + " lunges", "^lunge " + times + " on the " + side + " side",
              "^take a big step forward with {pos} " + side + " foot and ^bend {pos} knees"};
    case Family::kJumpInPlace:
      if (n == 1) {
        return {"^jump", "^jump up", "^jump in place", "^jump straight up", "^do a jump",
                a.amplitude > 1.1 ? "^jump high" : "^jump up once", "^jump up and ^land", "^spring up", "^bounce up once"};
      }
      return {"^jump " + times, "^jump up and down", "^jump in place " + times, "^jump up " + times,
              "^do " + NumberWord(n) + " jumps", "^keep ~jump in place", "^bounce up and down"};
    case Family::kJumpForward:
      if (n == 1) {
        return {"^jump forward", "^leap forward", "^jump ahead", "^do a long jump", "^jump forward with both feet",
                "^make a jump forward"};
      }
      return {"^jump forward " + times, "^do " + NumberWord(n) + " jumps forward", "^leap forward " + times,
              "^jump ahead " + times};
    case Family::kJumpingJacks:
      return {"^do jumping jacks", "^do " + NumberWord(n) + " jumping jacks", "^perform jumping jacks",
              "^jump while ~spread {pos} arms and legs", with_tempo("^do jumping jacks"), "^do star jumps",
              "^do a set of jumping jacks"};
    case Family::kHop:
      return {"^hop on {pos} " + side + " leg", "^hop on one leg", "^hop on one foot",
              "^jump on {pos} " + side + " foot " + times, "^lift {pos} " + other + " foot and ^hop",
              "^hop " + times + " on {pos} " + side + " foot"};
    case Family::kFrontKick: {
      std::vector<std::string> out = {"^kick forward with {pos} " + side + " leg", "^kick with {pos} " + side + " foot",
                                      "^do a front kick with {pos} " + side + " leg", "^kick {pos} " + side + " leg forward",
                                      "^kick something in front with {pos} " + side + " foot", "^strike forward with {pos} " + side + " foot", "^lash out with {pos} " + side + " leg"};
      if (n > 1) out.push_back("^kick " + times + " with {pos} " + side + " leg");
      if (a.amplitude > 1.15) out.push_back("^kick high with {pos} " + side + " leg");
      return out;
    }
    case Family::kSideKick: {
      std::vector<std::string> out = {"^kick to the side with {pos} " + side + " leg", "^do a side kick with {pos} " + side + " leg",
                                      "^kick sideways with {pos} " + side + " foot", "^kick {pos} " + side + " leg out to the side"};
      if (n > 1) out.push_back("^do " + NumberWord(n) + " side kicks with {pos} " + side + " leg");
      return out;
    }
    case Family::kJab:
      return {n == 1 ? "^throw a jab" : "^throw " + NumberWord(n) + " jabs", "^jab with {pos} " + side + " hand",
              "^jab forward with {pos} " + side + " fist", "^throw quick jabs with {pos} " + side + " arm",
              "^punch quickly with {pos} " + side + " fist", n == 1 ? "^jab once" : "^jab " + times};
    case Family::kPunch:
      if (a.both) {
        return {"^punch with both fists", "^throw " + NumberWord(n) + " punches with alternating hands",
                "^punch forward with both hands", "^punch the air " + times, "^throw punches with both arms"};
      }
      return {"^punch forward with {pos} " + side + " hand", "^throw a punch with {pos} " + side + " arm",
              n == 1 ? "^punch once" : "^punch " + times + " with {pos} " + side + " fist",
              "^punch the air with {pos} " + side + " fist", "^hit the air with {pos} " + side + " hand", "^strike forward with {pos} " + side + " fist", "^throw a straight|ADJ punch with {pos} " + side + " hand",
              n == 1 ? "^punch forward" : "^throw " + NumberWord(n) + " punches"};
    case Family::kUppercut:
      return {"^throw an uppercut with {pos} " + side + " hand", n == 1 ? "^do an uppercut" : "^do " + NumberWord(n) + " uppercuts",
              "^punch upward with {pos} " + side + " fist", "^throw " + std::string(n == 1 ? "an uppercut" : NumberWord(n) + " uppercuts"),
              "^swing {pos} " + side + " fist up in an uppercut"};
    case Family::kBoxingCombo:
      return {"^throw a combination of punches", "^do a boxing combination", "^throw a series of punches",
              "^punch like a boxer", "^jab , ^punch and ^throw a hook", "^throw a jab and a cross and then a hook",
              "^get into a boxing stance and ^throw punches"};
    case Family::kWave:
      return {"^wave with {pos} " + side + " hand", "^wave {pos} " + side + " hand", "^wave goodbye",
              "^wave hello with {pos} " + side + " hand", "^raise {pos} " + side + " hand and ^wave",
              "^wave {pos} " + side + " arm " + std::string(tempo.empty() ? "back and forth" : tempo.front()),
              "^greet someone with a wave", "^signal with {pos} " + side + " hand"};
    case Family::kWaveBoth:
      return {"^wave both hands", "^wave with both arms above {pos} head", "^wave both arms in the air",
              "^raise both hands and ^wave", "^wave both hands over {pos} head"};
    case Family::kRaiseArms: {
      std::vector<std::string> out;
      const std::string arms = a.both ? "{pos} arms" : "{pos} " + side + " arm";
      const std::string hands = a.both ? "both hands" : "{pos} " + side + " hand";
      if (a.variant == 0) out = {"^raise " + arms + " forward", "^lift " + arms + " in front", "^raise " + arms + " to shoulder height", "^hold " + arms + " out in front"};
      if (a.variant == 1) out = {"^raise " + arms + " to the side", "^lift " + arms + " out to the sides", "^hold " + arms + " out sideways", "^spread " + arms + " wide"};
      if (a.variant == 2) out = {"^raise " + arms + " above {pos} head", "^put " + hands + " up", "^lift " + arms + " overhead", "^reach up with " + hands};
      if (n > 1) out.push_back("^raise and ^lower " + arms + " " + times);
      return out;
    }
    case Family::kClap:
      return {"^clap", "^clap {pos} hands", "^clap " + times, "^clap {pos} hands together", "^applaud", "^clap along",
              with_tempo("^clap {pos} hands"), "^clap {pos} hands " + times};
    case Family::kBow:
      return {"^bow", "^bow down", "^take a bow", "^bend forward in a bow", a.amplitude > 1.1 ? "^bow deeply" : "^bow slightly",
              n > 1 ? "^bow " + times : "^bow once", "^bow with respect", "^bend at the waist", "^bow politely"};
    case Family::kStretch:
      if (a.variant == 0) {
        return {"^stretch {pos} arms overhead and ^lean to each side", "^do side stretches", "^bend to the left|NOUN and right|NOUN with {pos} arms up",
                "^stretch {pos} sides", "^raise {pos} arms and ^bend side to side"};
      }
      if (a.variant == 1) {
        return {"^stretch {pos} arms up", "^reach up high", "^stretch upward", "^stretch both arms over {pos} head",
                "^stretch up toward the sky"};
      }
      return {"^twist {pos} torso with {pos} arms out", "^stretch {pos} arms out and ^twist", "^rotate {pos} upper body side to side",
              "^twist side to side with {pos} arms spread"};
    case Family::kBalance:
      return {"^balance on {pos} " + other + " leg", "^stand on one leg", "^balance on one foot", "^keep {pos} balance on one leg",
              a.variant == 0 ? "^lift {pos} " + side + " knee and ^balance" : "^lift {pos} " + side + " leg behind and ^balance",
              "^hold {pos} balance on {pos} " + other + " foot", "^stand on {pos} " + other + " leg with {pos} arms out"};
    case Family::kDance:
      if (a.variant == 1) {
        return {"^dance the twist", "^twist {pos} hips to the music", "^dance in place", "^do a twist dance",
                "^dance on the spot"};
      }
      return {"^dance", "^do a simple dance step", "^dance side to side", "^step side to side to the music",
              "^do a little dance", "^dance with {pos} arms swinging", "^step and ^touch side to side", "^groove to the beat", "^bop to the rhythm"};
    case Family::kArmCircles: {
      const std::string way = a.variant == 0 ? "forward" : "backward";
      return {"^make circles with {pos} arms", "^do arm circles", "^rotate {pos} arms in circles",
              "^circle {pos} arms " + way, "^swing {pos} arms in small circles", "^do " + way + " arm circles", "^rotate {pos} shoulders with {pos} arms out"};
    }
    case Family::kToeTouch:
      return {"^bend down and ^touch {pos} toes", "^touch {pos} toes", "^reach down to {pos} toes", "^bend over",
              "^bend forward and ^reach for the floor", "^fold forward", "^stoop down", n > 1 ? "^touch {pos} toes " + times : "^bend down once"};
    case Family::kLookAround:
      if (a.variant == 1) {
        return {"^shade {pos} eyes and ^look around", "^look into the distance", "^look around with a hand over {pos} eyes"};
      }
      return {"^look around", "^look left|ADV and right|ADV", "^turn {pos} head from side to side",
              "^look to the left|NOUN and then to the right|NOUN", "^glance around", "^scan the area", "^peer around"};
    case Family::kSwim:
      if (a.variant == 0) {
        return {"^swim", "^swim forward", "^swim the front crawl", "^make swimming strokes with {pos} arms",
                "^swim freestyle", "^float and ^swim", "^paddle forward as if ~swim", "^swim through the water"};
      }
      return {"^swim breaststroke", "^swim forward with breaststroke", "^swim the breaststroke", "^swim like a frog"};
    case Family::kViolin:
      return {"^play the violin", "^play a violin", "^pretend to|PART play|VERB the violin", "^play a song on the violin",
              "^move the bow of a violin", "^play an imaginary violin", "^perform on the violin", "^fiddle on a violin"};
    case Family::kCarryBox:
      return {"^carry a box", "^walk forward ~carry a box", "^carry a heavy box forward", "^walk with a box in {pos} hands",
              "^carry a package while ~walk", "^hold a box and ^walk ahead", "^haul a box forward", "^lug a box across the room"};
    case Family::kClimbLadder:
      return {"^climb a ladder", "^climb up a ladder", "^climb up the rungs of a ladder", "^go up a ladder", "^ascend a ladder", "^scale a ladder",
              "^climb " + NumberWord(std::clamp(n, 1, 8)) + " rungs of a ladder"};
    case Family::kCount: break;
  }
  return {"^move"};
}

// Phrases that end a one-action sentence, by how fast the action is.
std::vector<std::string> Tails(const ActionSpec& a) {
  if (a.tempo > 1.15 || a.speed > 3.5) return {"at a fast pace", "with a lot of energy", "in a hurry", "without a pause"};
  if (a.tempo < 0.85) return {"at a slow pace", "in a relaxed way", "without hurrying", "with great care"};
  return {"for a few seconds", "for a moment", "at an even pace", "in a calm way"};
}

// "a person" -> "a tall person" (the body size parameter); "someone" stays as it is.
std::string SizedSubject(const std::string& phrase, const std::string& adjective) {
  for (const char* article : {"a ", "an ", "the "}) {
    const std::string prefix = article;
    if (phrase.rfind(prefix, 0) == 0) {
      const std::string determiner = prefix == "an " ? "a " : prefix;
      return determiner + adjective + " " + phrase.substr(prefix.size());
    }
  }
  return phrase;
}

// Sentences around one, two or three verb phrases ({S} subject, {1} {2} {3} the phrases in the
// third person, {1i} {2i} their -ing forms).
const std::vector<std::string>& Frames(int actions, bool from_rest = true) {
  // Swimming starts and ends in the stroke: no "stands" or "stops" around it.
  static const std::vector<std::string> moving = {"{S} {1}", "{S} is {1i}", "{S} {1i}", "{S} {1} {T}"};
  if (actions == 1 && !from_rest) return moving;
  static const std::vector<std::string> one = {"{S} {1}", "{S} {1}", "{S} is {1i}", "{S} {1i}", "{S} {1} and then ^stop",
                                               "{S} {1} , then ^stand still", "{S} ^stand and then {1}", "{S} {1} {T}",
                                               "{S} is {1i} {T}"};
  static const std::vector<std::string> two = {"{S} {1} , then {2}",       "{S} {1} and then {2}",
                                               "{S} {1} before {2i}",      "{S} first {1} and then {2}",
                                               "after {1i} , {S} {2}",     "{S} {1} and {2}",
                                               "{S} is {1i} and then {2i}"};
  static const std::vector<std::string> three = {"{S} {1} , {2} , and then {3}", "{S} {1} , then {2} , and finally {3}",
                                                 "{S} first {1} , then {2} and then {3}", "{S} {1} , {2} and {3}",
                                                 "after {1i} , {S} {2} and then {3}"};
  return actions <= 1 ? one : (actions == 2 ? two : three);
}

TaggedCaption Sentence(const std::string& frame, const std::vector<std::string>& phrases, const std::string& subject,
                       const std::string& possessive, const std::string& tail) {
  // Expand the sentence: each {k} / {ki} is expanded on its own (its own verb form), the rest
  // with the third person.
  TaggedCaption caption;
  std::string rest = frame;
  Replace(rest, "{S}", subject);
  Replace(rest, "{T}", tail);
  size_t at = 0;
  std::string literal;
  auto flush = [&](VerbForm form) {
    if (literal.empty()) return;
    TaggedCaption part = ExpandTemplate(literal, form);
    caption.insert(caption.end(), part.begin(), part.end());
    literal.clear();
  };
  while (at < rest.size()) {
    if (rest[at] == '{') {
      const size_t close = rest.find('}', at);
      const std::string key = rest.substr(at + 1, close - at - 1);
      flush(VerbForm::kThirdPerson);
      const int index = key[0] - '1';
      const bool progressive = key.size() > 1 && key[1] == 'i';
      std::string phrase = phrases[static_cast<size_t>(index)];
      Replace(phrase, "{pos}", possessive);
      TaggedCaption part = ExpandTemplate(phrase, progressive ? VerbForm::kProgressive : VerbForm::kThirdPerson);
      caption.insert(caption.end(), part.begin(), part.end());
      at = close + 1;
    } else {
      literal += rest[at++];
    }
  }
  flush(VerbForm::kThirdPerson);
  return caption;
}

}  // namespace

std::vector<std::string> VerbPhraseTemplates(const ActionSpec& action) {
  Rng rng(0x5eed);
  std::vector<std::string> all;
  for (int i = 0; i < 4; ++i) {
    for (const std::string& t : Templates(action, rng)) {
      if (!t.empty() && std::find(all.begin(), all.end(), t) == all.end()) all.push_back(t);
    }
  }
  return all;
}

std::vector<TaggedCaption> MakeCaptions(const std::vector<ActionSpec>& actions, Rng& rng, int count, double body_scale,
                                        bool clip_from_rest) {
  std::vector<TaggedCaption> captions;
  std::set<std::string> seen;
  const bool from_rest = clip_from_rest && (actions.size() != 1 || actions.front().family != Family::kSwim);
  const auto& frames = Frames(static_cast<int>(actions.size()), from_rest);
  for (int attempt = 0; attempt < 200 && static_cast<int>(captions.size()) < count; ++attempt) {
    const Subject& subject = rng.Pick(Subjects());
    std::string phrase = subject.phrase;
    if (body_scale > 1.06 && rng.Chance(0.3)) phrase = SizedSubject(phrase, rng.Pick(std::vector<std::string>{"tall", "big", "large"}));
    if (body_scale < 0.94 && rng.Chance(0.3)) phrase = SizedSubject(phrase, rng.Pick(std::vector<std::string>{"short", "small", "little"}));
    const std::string tail = rng.Pick(Tails(actions.front()));
    std::string frame = rng.Pick(frames);
    std::vector<std::string> phrases;
    for (const ActionSpec& action : actions) {
      std::vector<std::string> options = Templates(action, rng);
      options.erase(std::remove(options.begin(), options.end(), std::string()), options.end());
      phrases.push_back(rng.Pick(options));
    }
    TaggedCaption caption = Sentence(frame, phrases, phrase, subject.possessive, tail);
    const std::string text = CaptionText(caption);
    if (seen.insert(text).second) captions.push_back(std::move(caption));
  }
  return captions;
}

std::vector<std::string> GrammarVocabulary(const std::vector<ActionSpec>& actions) {
  std::set<std::string> words;
  Rng rng(1);
  for (const Subject& subject : Subjects()) {
    const bool from_rest = actions.size() != 1 || actions.front().family != Family::kSwim;
    for (const std::string& frame : Frames(static_cast<int>(actions.size()), from_rest)) {
      std::vector<std::vector<std::string>> options;
      for (const ActionSpec& action : actions) options.push_back(VerbPhraseTemplates(action));
      // Every template of every action once (paired with the first of the others).
      for (size_t i = 0; i < actions.size(); ++i) {
        for (const std::string& t : options[i]) {
          std::vector<std::string> phrases;
          for (size_t j = 0; j < actions.size(); ++j) phrases.push_back(j == i ? t : options[j].front());
          for (const CaptionWord& word : Sentence(frame, phrases, subject.phrase, subject.possessive, Tails(actions.front()).front())) {
            if (word.pos != "PUNCT") words.insert(word.text);
          }
        }
      }
    }
  }
  (void)rng;
  return {words.begin(), words.end()};
}

}  // namespace rfb::motion::corpus
