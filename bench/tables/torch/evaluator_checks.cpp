#include "bench/tables/torch/evaluator_checks.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <map>
#include <random>
#include <set>
#include <sstream>

#include "methods/evaluator/inputs.h"
#include "methods/motion/corpus_grammar.h"

namespace rfb::tables {
namespace {

using evaluator::Evaluator;

std::string Format(const char* format, ...) __attribute__((format(printf, 1, 2)));
std::string Format(const char* format, ...) {
  char buffer[1024];
  va_list args;
  va_start(args, format);
  std::vsnprintf(buffer, sizeof buffer, format, args);
  va_end(args);
  return buffer;
}

std::vector<double> Concat(const metrics::RPrecisionResult& r) { return {r.top_k[0], r.top_k[1], r.top_k[2], r.mm_dist}; }

struct Substitute {
  const char* lemma;
  const char* replacement;
  const char* pos;  // "" = any tag
};

// Synonyms for the held-out paraphrases, fixed before any evaluator was scored. The first group
// the grammar uses rarely (one template among many: "stroll forward" only for slow walks), the
// second never.
const std::vector<Substitute>& Substitutes() {
  static const std::vector<Substitute> table = {
      {"walk", "stroll", "VERB"}, {"run", "sprint", "VERB"},   {"jog", "trot", "VERB"},       {"jump", "leap", "VERB"},
      {"squat", "crouch", "VERB"}, {"punch", "hit", "VERB"},   {"clap", "applaud", "VERB"},
      {"person", "fellow", ""},   {"man", "gentleman", ""},    {"woman", "girl", ""},         {"forward", "onward", ""},
      {"quickly", "swiftly", ""}, {"leg", "limb", ""},         {"dance", "boogie", "VERB"},   {"march", "parade", "VERB"},
      {"circle", "loop", ""},     {"raise", "elevate", "VERB"}, {"lift", "hoist", "VERB"},    {"throw", "hurl", "VERB"},
      {"stretch", "extend", "VERB"}, {"look", "gaze", "VERB"}};
  return table;
}

const Substitute* FindSubstitute(const motion::CaptionToken& token) {
  for (const Substitute& s : Substitutes()) {
    if (token.word == s.lemma && (s.pos[0] == '\0' || token.pos == s.pos)) return &s;
  }
  return nullptr;
}

// The written forms of a lemma with their replacements (walks -> strolls, legs -> limbs).
std::vector<std::pair<std::string, std::string>> Forms(const Substitute& s) {
  std::vector<std::pair<std::string, std::string>> forms;
  for (motion::VerbForm f : {motion::VerbForm::kThirdPerson, motion::VerbForm::kProgressive, motion::VerbForm::kBase}) {
    forms.emplace_back(motion::InflectVerb(s.lemma, f), motion::InflectVerb(s.replacement, f));
  }
  forms.emplace_back(std::string(s.lemma) + "s", std::string(s.replacement) + "s");
  return forms;
}

std::string ReplaceWords(const std::string& text, const std::map<std::string, std::string>& words) {
  std::string out, word;
  auto flush = [&] {
    auto it = words.find(word);
    out += it == words.end() ? word : it->second;
    word.clear();
  };
  for (char c : text) {
    if (std::isalpha(static_cast<unsigned char>(c))) {
      word += c;
    } else {
      flush();
      out += c;
    }
  }
  flush();
  return out;
}

std::string CI(const metrics::MeanCI& m, int digits = 3) { return Format("%.*f ± %.*f", digits, m.mean, digits, m.ci95); }

}  // namespace

std::optional<motion::Caption> HeldOutParaphrase(const motion::Caption& caption) {
  motion::Caption out = caption;
  std::map<std::string, std::string> words;
  bool changed = false;
  for (motion::CaptionToken& token : out.tokens) {
    const Substitute* s = FindSubstitute(token);
    if (!s) continue;
    token.word = s->replacement;
    for (const auto& [from, to] : Forms(*s)) words.emplace(from, to);
    changed = true;
  }
  if (!changed) return std::nullopt;
  out.text = ReplaceWords(caption.text, words);
  return out;
}

std::vector<std::string> ParaphraseSubstitutes() {
  std::vector<std::string> out;
  for (const Substitute& s : Substitutes()) out.push_back(s.replacement);
  return out;
}

motion::Features AddFeatureNoise(const motion::Features& features, const Eigen::VectorXd& std, double sigma, std::uint64_t seed) {
  motion::Features out = features;
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> normal(0.0, 1.0);  // test input only: its exact draws do not matter across libraries
  const int columns = evaluator::MotionInputDim(static_cast<int>(features.cols()));
  for (Eigen::Index t = 0; t < out.rows(); ++t) {
    for (int c = 0; c < columns; ++c) out(t, c) += sigma * std(c) * normal(rng);
  }
  return out;
}

EvaluatorChecks RunEvaluatorChecks(const Evaluator& evaluator, const motion::Dataset& dataset, const std::string& split_name,
                                   std::uint64_t seed, int replications) {
  EvaluatorChecks checks;
  std::ostringstream report;
  const EncodedSplit split = EncodeSplit(evaluator, dataset, split_name);
  const EncodedSplit train = EncodeSplit(evaluator, dataset, "train");
  checks.ground_truth = GroundTruthMetrics(evaluator, split, seed, replications);
  report << "Ground-Truth (" << split_name << " re-cropped, FID against its motions cropped once): " << RowText(checks.ground_truth) << "\n";

  // Shuffled: every caption against another clip's motion.
  const std::vector<metrics::MeanCI> shuffled = metrics::Replicate(replications, seed + 1, [&](std::mt19937_64& rng) {
    const std::vector<int> pairs = DrawCaptionPerClip(split, rng);
    const std::vector<int> order = metrics::RandomPermutation(static_cast<int>(pairs.size()), rng);
    std::vector<int> permuted;  // the motion of another clip's pair for every caption
    for (int i : order) permuted.push_back(split.pair_motion[static_cast<size_t>(pairs[static_cast<size_t>(i)])]);
    return Concat(metrics::RPrecisionAndMMDist(split.text(pairs, Eigen::all), split.reference_motion(permuted, Eigen::all), rng));
  });
  checks.shuffled_top1 = shuffled[0];
  checks.shuffled_top3 = shuffled[2];
  report << "Shuffled captions: Top1 " << CI(shuffled[0]) << " (chance 1/32 = 0.031), Top3 " << CI(shuffled[2]) << " (chance 3/32 = 0.094)\n";

  // How far the split is from train: FID(split, train), and the finite-sample floor of that
  // comparison: FID between a random subset of the train motions of the split's size and the
  // rest of the train motions (same distribution), over 10 random subsets (mean and largest).
  {
    checks.fid_split_train = metrics::Fid(split.reference_motion, train.reference_motion);
    std::vector<double> floors;
    const int train_rows = static_cast<int>(train.reference_motion.rows());
    const int n = std::min(static_cast<int>(split.reference_motion.rows()), train_rows / 2);
    for (int r = 0; r < 10; ++r) {
      std::mt19937_64 rng(metrics::ReplicationSeed(seed ^ 0xf100full, r));
      const std::vector<int> order = metrics::RandomPermutation(train_rows, rng);
      const std::vector<int> a(order.begin(), order.begin() + n), b(order.begin() + n, order.end());
      floors.push_back(metrics::Fid(train.reference_motion(a, Eigen::all), train.reference_motion(b, Eigen::all)));
    }
    checks.fid_floor = metrics::MeanWithCI(floors).mean;
    checks.fid_floor_max = *std::max_element(floors.begin(), floors.end());
    report << Format("FID(%s vs train) %.4f; its floor (%d train motions vs the other %d, same distribution; 10 random subsets): mean %.4f, largest %.4f\n",
                     split_name.c_str(), checks.fid_split_train, n, train_rows - n, checks.fid_floor, checks.fid_floor_max);
  }

  // Noise: FID of the split's motions with noise against the same motions clean.
  checks.noise_levels = {0.0, 0.05, 0.1, 0.2, 0.5, 1.0, 2.0};
  std::vector<motion::Features> clean;
  for (const std::string& id : split.clip_ids) clean.push_back(dataset.Find(id)->features);
  std::vector<const motion::Features*> clean_pointers;
  for (const auto& f : clean) clean_pointers.push_back(&f);
  const Eigen::MatrixXd clean_embeddings = evaluator.EncodeMotions(clean_pointers);
  report << "FID(noisy, clean) under feature noise (sigma x feature std):";
  for (size_t level = 0; level < checks.noise_levels.size(); ++level) {
    std::vector<motion::Features> noisy;
    for (size_t i = 0; i < clean.size(); ++i) noisy.push_back(AddFeatureNoise(clean[i], evaluator.std(), checks.noise_levels[level], seed * 7919 + i));
    std::vector<const motion::Features*> pointers;
    for (const auto& f : noisy) pointers.push_back(&f);
    checks.noise_fid.push_back(metrics::Fid(evaluator.EncodeMotions(pointers), clean_embeddings));
    report << Format(" %.2f: %.3g", checks.noise_levels[level], checks.noise_fid.back()) << (level + 1 < checks.noise_levels.size() ? "," : "\n");
  }

  // Held-out paraphrases: the clips with a paraphrasable whole-clip caption, original vs paraphrased.
  std::vector<motion::Caption> originals, paraphrases;
  std::vector<int> motion_rows;
  for (size_t c = 0; c < split.clip_ids.size(); ++c) {
    const motion::MotionClip* clip = dataset.Find(split.clip_ids[c]);
    for (int pair : split.clip_pairs[c]) {
      const motion::Caption& caption = clip->captions[static_cast<size_t>(split.pair_caption[static_cast<size_t>(pair)])];
      if (auto p = HeldOutParaphrase(caption)) {
        originals.push_back(caption);
        paraphrases.push_back(*p);
        motion_rows.push_back(split.pair_motion[static_cast<size_t>(pair)]);
        break;  // one per clip
      }
    }
  }
  checks.paraphrased_clips = static_cast<int>(originals.size());
  const std::set<std::string> substitutes = [] {
    auto v = ParaphraseSubstitutes();
    return std::set<std::string>(v.begin(), v.end());
  }();
  int train_captions = 0, with_substitute = 0;
  for (const std::string& id : dataset.splits.at("train")) {
    const motion::MotionClip* clip = dataset.Find(id);
    for (const motion::Caption& caption : clip->captions) {
      ++train_captions;
      if (std::any_of(caption.tokens.begin(), caption.tokens.end(), [&](const motion::CaptionToken& t) { return substitutes.count(t.word) > 0; })) {
        ++with_substitute;
      }
    }
  }
  checks.substitute_caption_fraction = train_captions ? static_cast<double>(with_substitute) / train_captions : 0.0;
  bool paraphrase_ok = false;
  if (checks.paraphrased_clips >= 32) {
    std::vector<const std::vector<motion::CaptionToken>*> a, b;
    for (const auto& c : originals) a.push_back(&c.tokens);
    for (const auto& c : paraphrases) b.push_back(&c.tokens);
    const Eigen::MatrixXd motion = split.reference_motion(motion_rows, Eigen::all);
    const Eigen::MatrixXd text_a = evaluator.EncodeTexts(a), text_b = evaluator.EncodeTexts(b);
    // The same shuffles for both (same seed), so the difference is the wording alone.
    const auto orig = metrics::Replicate(replications, seed + 2, [&](std::mt19937_64& rng) { return Concat(metrics::RPrecisionAndMMDist(text_a, motion, rng)); });
    const auto para = metrics::Replicate(replications, seed + 2, [&](std::mt19937_64& rng) { return Concat(metrics::RPrecisionAndMMDist(text_b, motion, rng)); });
    checks.original_top1 = orig[0];
    checks.original_top3 = orig[2];
    checks.paraphrased_top1 = para[0];
    checks.paraphrased_top3 = para[2];
    paraphrase_ok = checks.original_top3.mean - checks.paraphrased_top3.mean < 0.1;
    report << Format("Held-out paraphrases (%d clips; %.1f%% of the train captions contain a substitute; e.g. \"%s\" -> \"%s\"): ",
                     checks.paraphrased_clips, 100.0 * checks.substitute_caption_fraction, originals.front().text.c_str(),
                     paraphrases.front().text.c_str())
           << "Top3 " << CI(orig[2]) << " -> " << CI(para[2]) << Format(" (drop %.3f)", orig[2].mean - para[2].mean) << ", Top1 "
           << CI(orig[0]) << " -> " << CI(para[0]) << "\n";
  } else {
    report << "Held-out paraphrases: only " << checks.paraphrased_clips << " clips have one (need 32)\n";
  }

  const bool top3_ok = checks.ground_truth.top3.mean >= 0.85;
  // Chance top-3 is 3/32; allow the replication noise of a few hundred clips.
  const bool shuffled_ok = std::abs(checks.shuffled_top3.mean - 3.0 / 32.0) < 0.05 && std::abs(checks.shuffled_top1.mean - 1.0 / 32.0) < 0.03;
  // Rising: never lower than at the level before, and strictly higher once the FID is above
  // round-off (FID is clamped at 0, and noise of a few percent of a feature's std moves the
  // embeddings by less than float precision shows).
  bool rising = true;
  for (size_t i = 1; i < checks.noise_fid.size(); ++i) {
    rising = rising && checks.noise_fid[i] >= checks.noise_fid[i - 1] && (checks.noise_fid[i - 1] < 1e-6 || checks.noise_fid[i] > checks.noise_fid[i - 1]);
  }
  rising = rising && checks.noise_fid.back() > 1e-3;
  checks.passed = top3_ok && shuffled_ok && rising && paraphrase_ok;
  report << "checks: top-3 >= 0.85 " << (top3_ok ? "PASS" : "FAIL") << ", shuffled at chance " << (shuffled_ok ? "PASS" : "FAIL")
         << ", noise FID rising " << (rising ? "PASS" : "FAIL") << ", paraphrase drop < 0.1 " << (paraphrase_ok ? "PASS" : "FAIL") << "\n";
  checks.report = report.str();
  return checks;
}

}  // namespace rfb::tables
