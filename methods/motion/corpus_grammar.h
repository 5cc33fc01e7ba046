// Captions with part-of-speech tokens, written the way HumanML3D's texts/ files are:
//   a person walks forward.#a/DET person/NOUN walk/VERB forward/ADV#0.0#0.0
// (lemma/POS tokens with spaCy's universal tags, punctuation dropped from the tokens).
//
// Captions are built from templates. A template is a space-separated list of items:
//   word          looked up in the lexicon (POS and lemma); an unknown word is an error
//   word|POS      the word with this tag (for words whose tag depends on use: "left|ADV")
//   ^lemma        a verb, inflected to the form the caller asks for (walks / walking / walk)
//   ~lemma        a verb always in its -ing form ("walks forward ~carry a box")
//   ,             punctuation, attached to the previous word in the text, not tokenised
// The lexicon is embedded in corpus_grammar.cpp.
#pragma once

#include <string>
#include <vector>

namespace rfb::motion {

struct CaptionWord {
  std::string text;   // as written in the caption ("walks")
  std::string lemma;  // as written in the token ("walk")
  std::string pos;    // "VERB", "NOUN", ..., "PUNCT"
};

using TaggedCaption = std::vector<CaptionWord>;

enum class VerbForm { kThirdPerson, kProgressive, kBase };

// Expands a template into words (see the header comment). Throws std::logic_error for a word
// missing from the lexicon: templates are part of the program, so that is a bug, not bad input.
TaggedCaption ExpandTemplate(const std::string& pattern, VerbForm form = VerbForm::kThirdPerson);

// Inflection of an English verb lemma ("run" -> "runs" / "running").
std::string InflectVerb(const std::string& lemma, VerbForm form);

// "a person walks forward." (first letter kept lower case, as most HumanML3D captions; a final
// period added when the caption has no end punctuation).
std::string CaptionText(const TaggedCaption& caption);
// "a/DET person/NOUN walk/VERB forward/ADV".
std::string CaptionTokens(const TaggedCaption& caption);
// "<text>#<tokens>#0.0#0.0": one line of a HumanML3D texts/<id>.txt file (whole clip).
std::string HumanML3DCaptionLine(const TaggedCaption& caption);

// POS tag and lemma of a lexicon word; false when the word is not in the lexicon.
bool LookUpWord(const std::string& word, std::string* pos, std::string* lemma);

// The universal POS tags a caption may use.
const std::vector<std::string>& CaptionPosTags();

}  // namespace rfb::motion
