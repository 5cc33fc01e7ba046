// Paraphrase grammar for the synthetic corpus: three distinct captions per clip, each describing
// the clip's actions in order with their parameters (direction, limb, count, speed, ...).
#pragma once

#include <string>
#include <vector>

#include "methods/motion/corpus_grammar.h"
#include "methods/motion/corpus_motion.h"

namespace rfb::motion::corpus {

// Verb-phrase templates (corpus_grammar.h syntax) for one action; {pos} stands for the
// subject's possessive pronoun. Every alternative is a valid description of the action.
std::vector<std::string> VerbPhraseTemplates(const ActionSpec& action);

// `count` distinct captions for a clip made of `actions` (performed in that order); a body
// scale well above or below 1 sometimes shows as "a tall person" / "a short person". A clip of
// one action that is not `from_rest` (already moving at its start and end: swimming, a gait cut
// mid-stride) gets no "stands" or "stops" around it.
std::vector<TaggedCaption> MakeCaptions(const std::vector<ActionSpec>& actions, Rng& rng, int count = 3,
                                        double body_scale = 1.0, bool from_rest = true);

// Every caption the grammar can produce for `actions` would use only lexicon words: expands all
// templates with every subject (used by the tests). Returns the distinct words seen.
std::vector<std::string> GrammarVocabulary(const std::vector<ActionSpec>& actions);

}  // namespace rfb::motion::corpus
