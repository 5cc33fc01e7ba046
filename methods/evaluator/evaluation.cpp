#include "methods/evaluator/evaluation.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <map>
#include <random>
#include <set>
#include <sstream>

#include "methods/motion/corpus_grammar.h"
#include "sim/util/error.h"

namespace rfb::evaluator {
namespace {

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

Eigen::MatrixXd Rows(const Eigen::MatrixXd& m, const std::vector<int>& rows) {
  Eigen::MatrixXd out(static_cast<Eigen::Index>(rows.size()), m.cols());
  for (size_t i = 0; i < rows.size(); ++i) out.row(static_cast<Eigen::Index>(i)) = m.row(rows[i]);
  return out;
}

// One caption per clip (replication-dependent): rows of split.text and split.motion.
void DrawPairs(const EncodedSplit& split, std::mt19937_64& rng, std::vector<int>* text_rows, std::vector<int>* motion_rows) {
  text_rows->clear();
  motion_rows->clear();
  for (const std::vector<int>& pairs : split.clip_pairs) {
    if (pairs.empty()) continue;
    const int pair = pairs[metrics::UniformIndex(rng, pairs.size())];
    text_rows->push_back(pair);
    motion_rows->push_back(split.pair_motion[static_cast<size_t>(pair)]);
  }
}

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

int DiversityPairs(Eigen::Index samples) { return static_cast<int>(std::min<Eigen::Index>(300, samples / 2)); }

EncodedSplit EncodeSplit(const Evaluator& evaluator, const motion::Dataset& dataset, const std::string& split) {
  auto it = dataset.splits.find(split);
  if (it == dataset.splits.end()) ThrowInputError(dataset.root + "/" + split + ".txt", 0, "no such split");
  const double fps = dataset.skeleton ? dataset.skeleton->fps : 20.0;
  EncodedSplit out;
  std::vector<MatrixRXf> motions;
  std::vector<TextInput> texts;
  for (const std::string& id : it->second) {
    const motion::MotionClip* clip = dataset.Find(id);
    if (!clip || clip->features.rows() == 0) ThrowInputError(dataset.root + "/new_joint_vecs/" + id + ".npy", 0, "clip of the split without features");
    if (clip->captions.empty()) ThrowInputError(dataset.root + "/texts/" + id + ".txt", 0, "clip of the split without captions");
    std::vector<int> pairs;
    std::map<std::pair<int, int>, int> crops;  // (begin, end) -> motion row
    for (size_t c = 0; c < clip->captions.size(); ++c) {
      const auto [begin, end] = motion::CaptionFrameRange(clip->captions[c], static_cast<int>(clip->features.rows()), fps);
      if (end - begin < 2 * kFramesPerStep) continue;
      auto [slot, fresh] = crops.emplace(std::make_pair(begin, end), static_cast<int>(motions.size()));
      if (fresh) {
        const motion::Features crop = clip->features.middleRows(begin, end - begin);
        motions.push_back(MakeMotionInput(crop, evaluator.mean(), evaluator.std(), dataset.root + "/new_joint_vecs/" + id + ".npy"));
      }
      pairs.push_back(static_cast<int>(texts.size()));
      texts.push_back(MakeTextInput(clip->captions[c].tokens, evaluator.word_vectors()));
      out.pair_clip.push_back(static_cast<int>(out.clip_ids.size()));
      out.pair_caption.push_back(static_cast<int>(c));
      out.pair_motion.push_back(slot->second);
    }
    if (pairs.empty()) continue;
    out.clip_ids.push_back(id);
    out.clip_pairs.push_back(std::move(pairs));
  }
  out.motion = evaluator.EncodeMotionInputs(motions);
  out.text = evaluator.EncodeTextInputs(texts);
  return out;
}

tables::GenerationMetrics GroundTruthMetrics(const EncodedSplit& split, const Eigen::MatrixXd& reference_motion, std::uint64_t seed,
                                             int replications) {
  tables::GenerationMetricOptions options;
  options.replications = replications;
  options.seed = seed;
  options.diversity.pairs = DiversityPairs(static_cast<Eigen::Index>(split.clip_ids.size()));
  return tables::EvaluateGeneration(
      [&](int replication) {
        // The caption draw has its own stream, apart from the metrics' draws.
        std::mt19937_64 rng(metrics::ReplicationSeed(seed ^ 0xca97105ull, replication));
        std::vector<int> text_rows, motion_rows;
        DrawPairs(split, rng, &text_rows, &motion_rows);
        tables::GenerationEmbeddings e;
        e.text = Rows(split.text, text_rows);
        e.generated = Rows(split.motion, motion_rows);
        e.real = reference_motion;
        return e;
      },
      options);
}

tables::GenerationMetrics MatchedMetrics(const Eigen::MatrixXd& text, const Eigen::MatrixXd& motion,
                                         const Eigen::MatrixXd& reference_motion, std::uint64_t seed, int replications,
                                         const std::vector<Eigen::MatrixXd>& multimodality,
                                         const metrics::MultiModalityOptions& multimodality_options) {
  tables::GenerationMetricOptions options;
  options.replications = replications;
  options.seed = seed;
  options.diversity.pairs = DiversityPairs(motion.rows());
  options.multimodality = multimodality_options;
  tables::GenerationEmbeddings e;
  e.text = text;
  e.generated = motion;
  e.real = reference_motion;
  e.multimodality = multimodality;
  return tables::EvaluateGeneration(e, options);
}

std::string RowText(const tables::GenerationMetrics& row) {
  return "Top1 " + CI(row.top1) + " | Top2 " + CI(row.top2) + " | Top3 " + CI(row.top3) + " | FID " + CI(row.fid, 4) + " | MM-Dist " +
         CI(row.mm_dist) + " | Div " + CI(row.diversity) + (row.multimodality ? " | MModality " + CI(*row.multimodality) : std::string()) +
         Format(" (%d samples, %d replications)", row.samples, row.replications);
}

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
  const int columns = MotionInputDim(static_cast<int>(features.cols()));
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
  checks.ground_truth = GroundTruthMetrics(split, train.motion, seed, replications);
  report << "Ground-Truth (" << split_name << ", FID against train): " << RowText(checks.ground_truth) << "\n";

  // Shuffled: every caption against another clip's motion.
  const std::vector<metrics::MeanCI> shuffled = metrics::Replicate(replications, seed + 1, [&](std::mt19937_64& rng) {
    std::vector<int> text_rows, motion_rows;
    DrawPairs(split, rng, &text_rows, &motion_rows);
    const std::vector<int> order = metrics::RandomPermutation(static_cast<int>(motion_rows.size()), rng);
    std::vector<int> permuted;
    for (int i : order) permuted.push_back(motion_rows[static_cast<size_t>(i)]);
    return Concat(metrics::RPrecisionAndMMDist(Rows(split.text, text_rows), Rows(split.motion, permuted), rng));
  });
  checks.shuffled_top1 = shuffled[0];
  checks.shuffled_top3 = shuffled[2];
  report << "Shuffled captions: Top1 " << CI(shuffled[0]) << " (chance 1/32 = 0.031), Top3 " << CI(shuffled[2]) << " (chance 3/32 = 0.094)\n";

  // The finite-sample floor of FID(test vs train): FID between a random subset of the train
  // motions of the test split's size and the rest of the train motions (same distribution),
  // over 10 random subsets (mean and largest).
  {
    std::vector<double> floors;
    for (int r = 0; r < 10; ++r) {
      std::mt19937_64 rng(metrics::ReplicationSeed(seed ^ 0xf100full, r));
      const std::vector<int> order = metrics::RandomPermutation(static_cast<int>(train.motion.rows()), rng);
      const size_t n = std::min(split.clip_ids.size(), order.size() / 2);
      const std::vector<int> a(order.begin(), order.begin() + static_cast<long>(n)), b(order.begin() + static_cast<long>(n), order.end());
      floors.push_back(metrics::Fid(Rows(train.motion, a), Rows(train.motion, b)));
    }
    checks.fid_floor = metrics::MeanWithCI(floors).mean;
    checks.fid_floor_max = *std::max_element(floors.begin(), floors.end());
    report << Format("FID floor (%zu train motions vs the other %lld, same distribution; 10 random subsets): mean %.4f, largest %.4f\n",
                     std::min(split.clip_ids.size(), static_cast<size_t>(train.motion.rows() / 2)),
                     static_cast<long long>(train.motion.rows()) - static_cast<long long>(std::min(split.clip_ids.size(), static_cast<size_t>(train.motion.rows() / 2))),
                     checks.fid_floor, checks.fid_floor_max);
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
    const Eigen::MatrixXd motion = Rows(split.motion, motion_rows);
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

}  // namespace rfb::evaluator
