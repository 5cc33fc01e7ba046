#include "methods/motion/corpus_grammar.h"

#include <algorithm>
#include <sstream>
#include <stdexcept>
#include <unordered_map>

namespace rfb::motion {
namespace {

// word POS [lemma]; one entry per line. Verbs that templates inflect with ^lemma need no entry.
// Tags follow spaCy's universal POS set as used in HumanML3D's token strings.
constexpr const char* kLexicon = R"(
a DET
an DET
the DET
this DET
that DET
each DET
every DET
both DET
another DET
some DET
his DET
her DET
their DET
its DET
he PRON
she PRON
they PRON
it PRON
someone PRON
somebody PRON
themselves PRON
himself PRON
herself PRON
person NOUN
man NOUN
woman NOUN
human NOUN
figure NOUN
individual NOUN
guy NOUN
lady NOUN
character NOUN
people NOUN
and CCONJ
or CCONJ
but CCONJ
then ADV
finally ADV
first ADV
afterwards ADV
again ADV
still ADV
forward ADV
forwards ADV forward
backward ADV
backwards ADV backward
back ADV
ahead ADV
straight ADV
sideways ADV
away ADV
around ADV
up ADV
down ADV
out ADV
outward ADV
overhead ADV
together ADV
apart ADV
slowly ADV
quickly ADV
briskly ADV
fast ADV
steadily ADV
casually ADV
calmly ADV
gently ADV
carefully ADV
energetically ADV
vigorously ADV
powerfully ADV
rapidly ADV
lightly ADV
firmly ADV
smoothly ADV
rhythmically ADV
repeatedly ADV
happily ADV
sadly ADV
angrily ADV
proudly ADV
nervously ADV
tiredly ADV
playfully ADV
high ADV
low ADV
deeply ADV
once ADV
twice ADV
in ADP
on ADP
at ADP
to ADP
with ADP
of ADP
into ADP
from ADP
over ADP
toward ADP
towards ADP toward
across ADP
along ADP
before ADP
after ADP
while SCONJ
as SCONJ
for ADP
about ADP
like ADP
above ADP
behind ADP
by ADP
than ADP
is AUX be
are AUX be
not PART
left ADJ
right ADJ
other ADJ
both DET
same ADJ
slow ADJ
quick ADJ
fast ADJ
brisk ADJ
steady ADJ
relaxed ADJ
normal ADJ
casual ADJ
moderate ADJ
leisurely ADJ
high ADJ
low ADJ
deep ADJ
shallow ADJ
small ADJ
big ADJ
large ADJ
wide ADJ
full ADJ
short ADJ
long ADJ
quick ADJ
strong ADJ
powerful ADJ
little ADJ
straight ADJ
upright ADJ
sharp ADJ
gentle ADJ
simple ADJ
happy ADJ
sad ADJ
angry ADJ
proud ADJ
confident ADJ
feminine ADJ
masculine ADJ
childish ADJ
old ADJ
tired ADJ
active ADJ
musical ADJ
giant ADJ
heavy ADJ
imaginary ADJ
invisible ADJ
single ADJ
tight ADJ
counterclockwise ADJ
clockwise ADJ
lively ADJ
playful ADJ
energetic ADJ
steady ADJ
balanced ADJ
circular ADJ
several ADJ
few ADJ
quarter ADJ
half ADJ
one NUM
two NUM
three NUM
four NUM
five NUM
six NUM
seven NUM
eight NUM
ninety NUM
degrees NOUN degree
leg NOUN
legs NOUN leg
foot NOUN
feet NOUN foot
knee NOUN
knees NOUN knee
arm NOUN
arms NOUN arm
hand NOUN
hands NOUN hand
fist NOUN
fists NOUN fist
elbow NOUN
elbows NOUN elbow
shoulder NOUN
shoulders NOUN shoulder
head NOUN
body NOUN
torso NOUN
waist NOUN
hips NOUN hip
back NOUN
chest NOUN
face NOUN
toes NOUN toe
step NOUN
steps NOUN step
stride NOUN
strides NOUN stride
pace NOUN
speed NOUN
time NOUN
times NOUN time
circle NOUN
direction NOUN
side NOUN
sides NOUN side
place NOUN
spot NOUN
turn NOUN
kick NOUN
kicks NOUN kick
punch NOUN
punches NOUN punch
jab NOUN
jabs NOUN jab
uppercut NOUN
uppercuts NOUN uppercut
hook NOUN
combination NOUN
combo NOUN
series NOUN
sequence NOUN
squat NOUN
squats NOUN squat
lunge NOUN
lunges NOUN lunge
jump NOUN
jumps NOUN jump
hop NOUN
hops NOUN hop
jack NOUN
jacks NOUN jack
wave NOUN
bow NOUN
stretch NOUN
dance NOUN
move NOUN
motion NOUN
movement NOUN
gesture NOUN
routine NOUN
exercise NOUN
workout NOUN
warm NOUN
position NOUN
stance NOUN
guard NOUN
balance NOUN
air NOUN
ground NOUN
floor NOUN
room NOUN
front NOUN
goodbye NOUN
hello NOUN
greeting NOUN
opponent NOUN
enemy NOUN
target NOUN
partner NOUN
music NOUN
beat NOUN
rhythm NOUN
water NOUN
pool NOUN
stroke NOUN
strokes NOUN stroke
violin NOUN
bow NOUN
instrument NOUN
song NOUN
box NOUN
package NOUN
crate NOUN
ladder NOUN
rungs NOUN rung
sword NOUN
blade NOUN
somebody PRON
something PRON
other ADJ
boxer NOUN
boxing NOUN
marching NOUN
soldier NOUN
way NOUN
path NOUN
ring NOUN
level NOUN
height NOUN
angle NOUN
manner NOUN
mood NOUN
style NOUN
attention NOUN
respect NOUN
palms NOUN palm
hand NOUN
distance NOUN
meter NOUN
meters NOUN meter
motions NOUN motion
front NOUN
forth ADV
without ADP
eyes NOUN eye
upper ADJ
sky NOUN
crawl NOUN
freestyle NOUN
breaststroke NOUN
frog NOUN
alternating ADJ
line NOUN
jog NOUN
set NOUN
jumping VERB jump
upward ADV
cross NOUN
slightly ADV
spread VERB
twist NOUN
swinging VERB swing
circles NOUN circle
all DET
beside ADP
politely ADV
stretches NOUN stretch
swimming NOUN
response NOUN
elderly ADJ
thug NOUN
street NOUN
tough ADJ
performer NOUN
energy NOUN
lot NOUN
confidence NOUN
briefly ADV
obstacles NOUN obstacle
movements NOUN movement
slashing VERB slash
downward ADV
if SCONJ
child NOUN
nervous ADJ
area NOUN
easy ADJ
star NOUN
through ADP
hurry NOUN
pause NOUN
hurrying VERB hurry
great ADJ
care NOUN
seconds NOUN second
moment NOUN
even ADJ
calm ADJ
tall ADJ
)";

// Verbs whose final consonant doubles before -ing (monosyllables ending consonant-vowel-consonant).
bool DoublesFinalConsonant(const std::string& lemma) {
  static const std::vector<std::string> doubling = {"run", "jog", "step", "hop", "clap", "swim", "skip",
                                                    "stop", "drop", "grab", "tap", "sit", "get", "put",
                                                    "spin", "strut", "chop", "flap", "bob",
                                                    "trot", "plan", "dip", "slip", "trip", "pat"};
  return std::find(doubling.begin(), doubling.end(), lemma) != doubling.end();
}

bool EndsWith(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() && s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

bool IsVowel(char c) { return c == 'a' || c == 'e' || c == 'i' || c == 'o' || c == 'u'; }

struct LexiconEntry {
  std::string pos;
  std::string lemma;
};

const std::unordered_map<std::string, LexiconEntry>& Lexicon() {
  static const std::unordered_map<std::string, LexiconEntry> lexicon = [] {
    std::unordered_map<std::string, LexiconEntry> map;
    std::istringstream in(kLexicon);
    std::string line;
    while (std::getline(in, line)) {
      std::istringstream fields(line);
      std::string word, pos, lemma;
      if (!(fields >> word >> pos)) continue;
      if (!(fields >> lemma)) lemma = word;
      map.emplace(word, LexiconEntry{pos, lemma});  // the first entry of a word wins
    }
    return map;
  }();
  return lexicon;
}

}  // namespace

const std::vector<std::string>& CaptionPosTags() {
  static const std::vector<std::string> tags = {"ADJ", "ADP",  "ADV",  "AUX",  "CCONJ", "DET",   "INTJ", "NOUN",
                                                "NUM", "PART", "PRON", "PROPN", "SCONJ", "VERB", "PUNCT"};
  return tags;
}

std::string InflectVerb(const std::string& lemma, VerbForm form) {
  if (form == VerbForm::kBase) return lemma;
  if (form == VerbForm::kThirdPerson) {
    if (lemma == "be") return "is";
    if (lemma == "have") return "has";
    if (lemma == "do") return "does";
    if (lemma == "go") return "goes";
    if (EndsWith(lemma, "s") || EndsWith(lemma, "sh") || EndsWith(lemma, "ch") || EndsWith(lemma, "x") ||
        EndsWith(lemma, "z")) {
      return lemma + "es";
    }
    if (lemma.size() >= 2 && lemma.back() == 'y' && !IsVowel(lemma[lemma.size() - 2])) {
      return lemma.substr(0, lemma.size() - 1) + "ies";
    }
    return lemma + "s";
  }
  // Progressive.
  if (lemma == "be") return "being";
  if (lemma == "lie") return "lying";
  if (DoublesFinalConsonant(lemma)) return lemma + lemma.back() + "ing";
  if (lemma.size() >= 2 && lemma.back() == 'e' && lemma[lemma.size() - 2] != 'e' && lemma[lemma.size() - 2] != 'y') {
    return lemma.substr(0, lemma.size() - 1) + "ing";
  }
  return lemma + "ing";
}

bool LookUpWord(const std::string& word, std::string* pos, std::string* lemma) {
  const auto& lexicon = Lexicon();
  auto it = lexicon.find(word);
  if (it == lexicon.end()) return false;
  if (pos) *pos = it->second.pos;
  if (lemma) *lemma = it->second.lemma;
  return true;
}

TaggedCaption ExpandTemplate(const std::string& pattern, VerbForm form) {
  TaggedCaption caption;
  std::istringstream in(pattern);
  std::string item;
  while (in >> item) {
    CaptionWord word;
    if (item == "," || item == "." || item == ";") {
      word = {item, item, "PUNCT"};
    } else if (item[0] == '^' || item[0] == '~') {
      word.lemma = item.substr(1);
      word.text = InflectVerb(word.lemma, item[0] == '^' ? form : VerbForm::kProgressive);
      word.pos = "VERB";
    } else if (auto bar = item.find('|'); bar != std::string::npos) {
      word.text = item.substr(0, bar);
      word.pos = item.substr(bar + 1);
      std::string lexicon_pos;
      if (!LookUpWord(word.text, &lexicon_pos, &word.lemma)) word.lemma = word.text;
    } else {
      word.text = item;
      if (!LookUpWord(item, &word.pos, &word.lemma)) {
        throw std::logic_error("caption grammar: word '" + item + "' is not in the lexicon (template: " + pattern + ")");
      }
    }
    caption.push_back(std::move(word));
  }
  return caption;
}

std::string CaptionText(const TaggedCaption& caption) {
  std::string text;
  for (const CaptionWord& word : caption) {
    if (word.pos == "PUNCT") {
      text += word.text;
      continue;
    }
    if (!text.empty()) text += ' ';
    text += word.text;
  }
  if (!text.empty() && text.back() != '.') {
    while (!text.empty() && (text.back() == ',' || text.back() == ';')) text.pop_back();
    text += '.';
  }
  return text;
}

std::string CaptionTokens(const TaggedCaption& caption) {
  std::string tokens;
  for (const CaptionWord& word : caption) {
    if (word.pos == "PUNCT") continue;
    if (!tokens.empty()) tokens += ' ';
    tokens += word.lemma + "/" + word.pos;
  }
  return tokens;
}

std::string HumanML3DCaptionLine(const TaggedCaption& caption) {
  return CaptionText(caption) + "#" + CaptionTokens(caption) + "#0.0#0.0";
}

}  // namespace rfb::motion
