#include "methods/generator/generate_motion.h"

#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "methods/motion/npy.h"
#include "methods/motion/stick_figure_svg.h"
#include "sim/util/atomic_file.h"
#include "sim/util/error.h"
#include "sim/util/hash.h"
#include "sim/util/random.h"

namespace rfb::generator {

namespace fs = std::filesystem;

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
  const motion::SkeletonSpec* skeleton = motion::SkeletonForFeatureDim(generator.vae().feature_dim());
  if (!skeleton) ThrowInputError(options.checkpoint, 0, "the VAE's feature width matches no known skeleton");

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
    summary.samples.push_back({id, r.rows, r.rows * kFramesPerLatent, r.noise_seed});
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
      const motion::Features features = generator.vae().Decode(latents[k]);
      const motion::JointPositions joints = motion::JointsFromFeatures(features, s.id);
      const auto rows = static_cast<std::int64_t>(joints.rows());
      motion::WriteNpy((stage / "new_joint_vecs" / (s.id + ".npy")).string(),
                       motion::NpyFromMatrix(features, motion::NpyDType::kFloat32));
      motion::WriteNpy((stage / "new_joints" / (s.id + ".npy")).string(),
                       motion::NpyFromMatrix(joints, motion::NpyDType::kFloat32, {rows, skeleton->num_joints, 3}));
      motion::WriteNpy((stage / "latents" / (s.id + ".npy")).string(),
                       motion::NpyFromMatrix(latents[k], motion::NpyDType::kFloat32));
      WriteFileAtomically((stage / "texts" / (s.id + ".txt")).string(), caption_line);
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

}  // namespace rfb::generator
