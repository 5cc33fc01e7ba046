#include "methods/generator/generate_motion.h"

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <numeric>
#include <random>
#include <sstream>

#include "methods/motion/npy.h"
#include "methods/motion/stick_figure_svg.h"
#include "sim/util/atomic_file.h"
#include "sim/util/error.h"
#include "sim/util/hash.h"
#include "sim/util/random.h"

namespace rfb::generator {

namespace fs = std::filesystem;

namespace {

// One sample's features, joints, latents and caption line in `dir`'s HumanML3D folders; the
// features last, so that their file says the sample is complete.
void WriteSampleFiles(const fs::path& dir, const std::string& id, const motion::Features& features, const motion::JointPositions& joints,
                      const Eigen::MatrixXd& latents, const std::string& caption_line, const motion::SkeletonSpec& skeleton) {
  const auto rows = static_cast<std::int64_t>(joints.rows());
  motion::WriteNpy((dir / "new_joints" / (id + ".npy")).string(),
                   motion::NpyFromMatrix(joints, motion::NpyDType::kFloat32, {rows, skeleton.num_joints, 3}));
  motion::WriteNpy((dir / "latents" / (id + ".npy")).string(), motion::NpyFromMatrix(latents, motion::NpyDType::kFloat32));
  WriteFileAtomically((dir / "texts" / (id + ".txt")).string(), caption_line);
  motion::WriteNpy((dir / "new_joint_vecs" / (id + ".npy")).string(), motion::NpyFromMatrix(features, motion::NpyDType::kFloat32));
}

const motion::SkeletonSpec& GeneratorSkeleton(const MotionGenerator& generator, const std::string& checkpoint) {
  const motion::SkeletonSpec* skeleton = motion::SkeletonForFeatureDim(generator.vae().feature_dim());
  if (!skeleton) ThrowInputError(checkpoint, 0, "the VAE's feature width matches no known skeleton");
  return *skeleton;
}

}  // namespace

GenerateSummary GenerateMotions(const MotionGenerator& generator, const GenerateOptions& options,
                                const std::string& out_dir) {
  const CaptionWords words = generator.Words(options.text);  // InputError for a text without words
  if (options.text.find_first_of("#\r\n") != std::string::npos) {
    ThrowInputError("TEXT", 0, "a caption line cannot hold '#' or a line break");  // texts/<id>.txt's format
  }
  if (options.count < 1 || options.count > 10000) ThrowInputError("--n", 0, "expected 1 to 10000 samples");
  const int given_rows = options.seconds != 0.0 ? MotionGenerator::RowsForSeconds(options.seconds) : 0;
  if (fs::exists(out_dir) && !options.overwrite)
    ThrowInputError(out_dir, 0, "output directory exists (pass --overwrite to replace it)");
  const motion::SkeletonSpec* skeleton = &GeneratorSkeleton(generator, options.checkpoint);

  GenerateSummary summary;
  summary.words = words.words;
  summary.unknown_words = words.unknown;
  std::vector<SampleRequest> requests;
  for (int k = 0; k < options.count; ++k) {
    SampleRequest r;
    r.text = options.text;
    r.noise_seed = BatchSeed(options.seed, 0, k);
    r.rows = given_rows > 0 ? given_rows : generator.DrawRows(BatchSeed(options.seed, 1, k));
    requests.push_back(r);
    char id[16];
    std::snprintf(id, sizeof(id), "%03d", k);
    summary.samples.push_back({id, generator.LatentTokens(r.rows), r.rows * kFramesPerLatent, r.noise_seed});
  }
  auto start = std::chrono::steady_clock::now();
  const std::vector<Eigen::MatrixXd> latents = generator.Sample(requests, options.sampling);
  summary.sampling_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();

  start = std::chrono::steady_clock::now();
  const fs::path stage = out_dir + ".stage." + std::to_string(::getpid());
  fs::remove_all(stage);
  for (const char* sub : {"new_joint_vecs", "new_joints", "latents", "texts", "filmstrip"})
    fs::create_directories(stage / sub);
  motion::Caption caption;
  caption.text = options.text;
  caption.tokens = TagCaptionWords(words.words);
  const std::string caption_line = motion::FormatCaptionLine(caption) + "\n";
  nlohmann::json samples = nlohmann::json::array();
  try {
    for (size_t k = 0; k < latents.size(); ++k) {
      const GeneratedSample& s = summary.samples[k];
      const motion::Features features = generator.Decode(latents[k], requests[k].rows);
      const motion::JointPositions joints = motion::JointsFromFeatures(features, s.id);
      WriteSampleFiles(stage, s.id, features, joints, latents[k], caption_line, *skeleton);
      motion::FilmstripOptions film;
      film.title = "\"" + options.text + "\" (sample " + s.id + ", seed " + std::to_string(options.seed) + ")";
      WriteFileAtomically((stage / "filmstrip" / (s.id + ".svg")).string(),
                          motion::StickFigureFilmstripSvg(joints, *skeleton, film, s.id));
      samples.push_back({{"id", s.id},
                         {"latent_rows", s.latent_rows},
                         {"frames", s.frames},
                         {"seconds", s.frames / skeleton->fps},
                         {"noise_seed", HashText(s.noise_seed)},
                         {"length", given_rows > 0 ? "given" : "drawn from the training captions"}});
    }
    const nlohmann::json manifest = {{"text", options.text},
                                     {"words", words.words},
                                     {"unknown_words", words.unknown},
                                     {"seed", options.seed},
                                     {"checkpoint", options.checkpoint},
                                     {"generator", generator.Describe()},
                                     {"ddim_steps", options.sampling.steps},
                                     {"guidance", options.sampling.guidance},
                                     {"sampling_threads", options.sampling.threads},  // the float bits depend on the split
                                     {"fps", skeleton->fps},
                                     {"seconds_requested", options.seconds},
                                     {"samples", samples}};
    WriteFileAtomically((stage / "manifest.json").string(), manifest.dump(2) + "\n");
    if (options.overwrite) fs::remove_all(out_dir);
    fs::rename(stage, out_dir);
  } catch (...) {
    std::error_code ignored;
    fs::remove_all(stage, ignored);  // nothing half-written is left behind
    throw;
  }
  summary.decoding_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return summary;
}

namespace {

constexpr std::uint64_t kCaptionStream = 0xc4a7105ull, kMultimodalStream = 0x3177a1ull;
constexpr int kLongestFrames = 196;   // HumanML3D's longest clip
constexpr int kShortestRange = 8;     // as the harness: shorter caption ranges are not scored

// One generation to make: where it goes, for which caption, and its request.
struct SplitSample {
  fs::path dir;         // relative: "", "draws/<r>" or "multimodal/<id>"
  std::string file_id;  // <id> of a draw, <k> of a MultiModality generation
  int clip = 0, caption = 0;
  SampleRequest request;
  bool features_only = false;  // MultiModality: just <k>.npy
};

fs::path SampleFile(const fs::path& root, const SplitSample& s) {
  return s.features_only ? root / s.dir / (s.file_id + ".npy") : root / s.dir / "new_joint_vecs" / (s.file_id + ".npy");
}

}  // namespace

SplitGenerateSummary GenerateForSplit(const MotionGenerator& generator, const motion::Dataset& dataset, const SplitGenerateOptions& options,
                                      const std::string& out_dir) {
  const auto split = dataset.splits.find(options.split);
  if (split == dataset.splits.end()) ThrowInputError(dataset.root + "/" + options.split + ".txt", 0, "no such split");
  if (options.draws < 1 || options.draws > 100) ThrowInputError("--replications", 0, "expected 1 to 100 draws per caption");
  if (options.mm_texts < 0 || (options.mm_texts > 0 && options.mm_samples < 2))
    ThrowInputError("--mm-texts/--mm-samples", 0, "expected mm-texts >= 0 and, with texts, mm-samples >= 2");
  if (fs::exists(out_dir) && !options.overwrite) ThrowInputError(out_dir, 0, "output directory exists (pass --overwrite to replace it)");
  const motion::SkeletonSpec& skeleton = GeneratorSkeleton(generator, options.checkpoint);
  const double fps = dataset.skeleton ? dataset.skeleton->fps : motion::kHumanML3DFps;

  // The clips and their usable captions (range of at least 8 frames).
  struct SplitClip {
    const motion::MotionClip* clip;
    std::vector<int> captions;
  };
  std::vector<SplitClip> clips;
  for (const std::string& id : split->second) {
    const motion::MotionClip* clip = dataset.Find(id);
    if (!clip || clip->features.rows() == 0) ThrowInputError(dataset.root + "/new_joint_vecs/" + id + ".npy", 0, "clip of the split without features");
    SplitClip c{clip, {}};
    for (size_t k = 0; k < clip->captions.size(); ++k) {
      const auto [begin, end] = motion::CaptionFrameRange(clip->captions[k], static_cast<int>(clip->features.rows()), fps);
      if (end - begin >= kShortestRange) c.captions.push_back(static_cast<int>(k));
    }
    if (!c.captions.empty()) clips.push_back(std::move(c));
  }
  if (clips.empty()) ThrowInputError(dataset.root + "/" + options.split + ".txt", 0, "no clip of the split has a caption of 8 frames or more");
  if (options.mm_texts > static_cast<int>(clips.size()))
    ThrowInputError("--mm-texts", 0, "expected at most the split's " + std::to_string(clips.size()) + " clips with captions");

  std::vector<SplitSample> samples;
  for (int r = 0; r < options.draws; ++r) {
    for (size_t c = 0; c < clips.size(); ++c) {
      const int ci = static_cast<int>(c);
      std::mt19937_64 rng(BatchSeed(options.seed ^ kCaptionStream, r, ci));
      SplitSample s;
      s.dir = r == 0 ? fs::path() : fs::path("draws") / std::to_string(r);
      s.file_id = clips[c].clip->id;
      s.clip = ci;
      s.caption = clips[c].captions[UniformBelow(rng, clips[c].captions.size())];
      const motion::Caption& caption = clips[c].clip->captions[static_cast<size_t>(s.caption)];
      const auto [begin, end] = motion::CaptionFrameRange(caption, static_cast<int>(clips[c].clip->features.rows()), fps);
      s.request.text = caption.text;
      s.request.rows = std::max(1, std::min(end - begin, kLongestFrames) / kFramesPerLatent);
      s.request.noise_seed = BatchSeed(options.seed, r, ci);
      samples.push_back(std::move(s));
    }
  }
  std::vector<int> mm_clips(clips.size());
  std::iota(mm_clips.begin(), mm_clips.end(), 0);
  {
    std::mt19937_64 rng(options.seed ^ kMultimodalStream);
    for (size_t i = 0; i < static_cast<size_t>(options.mm_texts); ++i)
      std::swap(mm_clips[i], mm_clips[i + UniformBelow(rng, mm_clips.size() - i)]);
    mm_clips.resize(static_cast<size_t>(options.mm_texts));
    std::sort(mm_clips.begin(), mm_clips.end());
  }
  for (const int c : mm_clips) {
    const SplitSample& first = samples[static_cast<size_t>(c)];  // draw 0 of clip c
    for (int k = 0; k < options.mm_samples; ++k) {
      SplitSample s = first;
      s.dir = fs::path("multimodal") / clips[static_cast<size_t>(c)].clip->id;
      s.file_id = std::to_string(k);
      s.features_only = true;
      s.request.noise_seed = BatchSeed(options.seed ^ kMultimodalStream, k, c);
      samples.push_back(std::move(s));
    }
  }

  // Settings that decide every file: a partial directory of other settings is refused.
  const nlohmann::json settings = {{"dataset", dataset.root},
                                   {"split", options.split},
                                   {"clips", clips.size()},
                                   {"mm_texts", options.mm_texts},
                                   {"mm_samples", options.mm_samples},
                                   {"seed", options.seed},
                                   {"generator", generator.Describe()},
                                   {"ddim_steps", options.sampling.steps},
                                   {"guidance", options.sampling.guidance},
                                   {"max_batch", options.sampling.max_batch},
                                   {"sampling_threads", options.sampling.threads}};
  const fs::path partial = out_dir + ".partial";
  const fs::path settings_file = partial / "settings.json";
  if (fs::exists(settings_file)) {
    std::ifstream in(settings_file);
    std::stringstream text;
    text << in.rdbuf();
    if (nlohmann::json::parse(text.str(), nullptr, false) != settings)
      ThrowInputError(settings_file.string(), 0, "a partial generation with other settings (delete " + partial.string() + " to start afresh)");
  } else {
    fs::create_directories(partial);
    WriteFileAtomically(settings_file.string(), settings.dump(2) + "\n");
  }
  for (const SplitSample& s : samples) {
    if (s.features_only) {
      fs::create_directories(partial / s.dir);
    } else {
      for (const char* sub : {"new_joint_vecs", "new_joints", "latents", "texts"}) fs::create_directories(partial / s.dir / sub);
    }
  }

  SplitGenerateSummary summary;
  summary.clips = static_cast<int>(clips.size());
  summary.samples = static_cast<int>(samples.size());
  const auto start = std::chrono::steady_clock::now();
  // Chunks of max_batch requests within each draw and within the MultiModality generations, so
  // that a draw's files do not depend on how many draws there are (a larger --replications adds
  // draws to the same files).
  std::vector<std::pair<size_t, size_t>> chunks;
  const size_t chunk = static_cast<size_t>(std::max(1, options.sampling.max_batch));
  for (size_t group = 0; group < samples.size(); group += clips.size()) {
    const size_t group_end = group < clips.size() * static_cast<size_t>(options.draws) ? group + clips.size() : samples.size();
    for (size_t first = group; first < group_end; first += chunk) chunks.emplace_back(first, std::min(group_end, first + chunk));
    if (group_end == samples.size()) break;
  }
  for (const auto& [first, last] : chunks) {
    const bool done = std::all_of(samples.begin() + static_cast<std::ptrdiff_t>(first), samples.begin() + static_cast<std::ptrdiff_t>(last),
                                  [&](const SplitSample& s) { return fs::exists(SampleFile(partial, s)); });
    if (done) {
      summary.resumed_samples += static_cast<int>(last - first);
      continue;
    }
    if (options.stop && options.stop->load()) {
      summary.stopped = true;
      return summary;
    }
    std::vector<SampleRequest> requests;
    for (size_t i = first; i < last; ++i) requests.push_back(samples[i].request);
    const std::vector<Eigen::MatrixXd> latents = generator.Sample(requests, options.sampling);
    for (size_t i = first; i < last; ++i) {
      const SplitSample& s = samples[i];
      const motion::Features features = generator.Decode(latents[i - first], s.request.rows);
      if (s.features_only) {
        motion::WriteNpy(SampleFile(partial, s).string(), motion::NpyFromMatrix(features, motion::NpyDType::kFloat32));
        continue;
      }
      motion::Caption caption = clips[static_cast<size_t>(s.clip)].clip->captions[static_cast<size_t>(s.caption)];
      caption.start_s = caption.end_s = 0.0;  // the generation is the caption's whole motion
      WriteSampleFiles(partial / s.dir, s.file_id, features, motion::JointsFromFeatures(features, s.file_id), latents[i - first],
                       motion::FormatCaptionLine(caption) + "\n", skeleton);
    }
    summary.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    if (options.progress) options.progress(static_cast<int>(last), summary.samples, summary.seconds);
  }

  nlohmann::json draws = nlohmann::json::array();
  for (const SplitSample& s : samples) {
    if (s.features_only) continue;
    draws.push_back({{"dir", s.dir.string()},
                     {"id", s.file_id},
                     {"caption", s.caption},
                     {"latent_rows", generator.LatentTokens(s.request.rows)},
                     {"frames", s.request.rows * kFramesPerLatent},
                     {"noise_seed", HashText(s.request.noise_seed)}});
  }
  nlohmann::json manifest = settings;
  manifest["draws"] = options.draws;
  manifest["checkpoint"] = options.checkpoint;
  manifest["multimodal_ids"] = nlohmann::json::array();
  for (const int c : mm_clips) manifest["multimodal_ids"].push_back(clips[static_cast<size_t>(c)].clip->id);
  manifest["samples"] = draws;
  WriteFileAtomically((partial / "manifest.json").string(), manifest.dump(2) + "\n");
  fs::remove(settings_file);
  if (options.overwrite) fs::remove_all(out_dir);
  fs::rename(partial, out_dir);
  summary.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return summary;
}

}  // namespace rfb::generator
