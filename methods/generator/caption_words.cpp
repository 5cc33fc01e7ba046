#include "methods/generator/caption_words.h"

#include <cctype>

#include "methods/motion/corpus_grammar.h"
#include "sim/util/error.h"

namespace rfb::generator {

std::vector<std::string> SplitCaptionWords(std::string_view text) {
  std::vector<std::string> words;
  std::string word;
  auto flush = [&] {
    while (!word.empty() && word.back() == '\'') word.pop_back();  // "runners'" -> "runners"
    if (!word.empty()) words.push_back(word);
    word.clear();
  };
  for (const char raw : text) {
    const unsigned char c = static_cast<unsigned char>(raw);
    if (std::isalnum(c) || c >= 0x80) {  // bytes of UTF-8 letters stay inside a word
      word += static_cast<char>(std::tolower(c));
    } else if (c == '\'' && !word.empty()) {
      word += '\'';
    } else {
      flush();
    }
  }
  flush();
  return words;
}

CaptionWords EmbedCaption(std::string_view text, const evaluator::WordVectors& vectors, const std::string& name) {
  CaptionWords out;
  out.words = SplitCaptionWords(text);
  if (out.words.empty())
    ThrowInputError(name, 0, "expected a text with at least one word, got \"" + std::string(text) + "\"");
  out.vectors.resize(static_cast<Eigen::Index>(out.words.size()), vectors.dim());
  for (size_t i = 0; i < out.words.size(); ++i) {
    if (!vectors.Lookup(out.words[i], out.vectors.row(static_cast<Eigen::Index>(i)).data())) {
      bool listed = false;
      for (const std::string& u : out.unknown) listed = listed || u == out.words[i];
      if (!listed) out.unknown.push_back(out.words[i]);
    }
  }
  return out;
}

std::vector<motion::CaptionToken> TagCaptionWords(const std::vector<std::string>& words) {
  std::vector<motion::CaptionToken> tokens;
  for (const std::string& word : words) {
    std::string pos, lemma;
    if (motion::LookUpWord(word, &pos, &lemma))
      tokens.push_back({lemma, pos});
    else
      tokens.push_back({word, "X"});
  }
  return tokens;
}

}  // namespace rfb::generator
