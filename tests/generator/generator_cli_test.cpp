// rfb generator train-vae / reconstruct: the reconstructed split is a HumanML3D-layout dataset
// that `rfb eval gen` scores; bad input exits 2. A tiny VAE on a small corpus.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include <nlohmann/json.hpp>

#include "methods/motion/corpus.h"
#include "methods/motion/dataset.h"
#include "methods/motion/npy.h"
#include "tests/test_support.h"

namespace rfb::generator {
namespace {

namespace fs = std::filesystem;

std::string ReadText(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// A synthetic corpus of `clips` clips at DIR/corpus.
void WriteSmallCorpus(const std::string& dir, int clips, std::uint64_t seed) {
  motion::CorpusOptions options;
  options.clips = clips;
  options.seed = seed;
  motion::WriteCorpus(dir + "/corpus", options);
}

TEST(GeneratorCli, ReconstructWritesADatasetThatEvalGenScores) {
  const std::string dir = test::TempDir();
  WriteSmallCorpus(dir, 300, 11);  // 45 test clips: R-Precision's batches of 32 fit

  const std::string tiny = " --model-dim 32 --layers 1 --heads 2 --ff-dim 64 --latent-dim 8 --window 32 --batch 16 --lr 1e-3";
  test::CliResult result =
      test::RunCli("generator train-vae --dataset " + dir + "/corpus --out " + dir + "/vae.ckpt --epochs 1 --seed 3" + tiny);
  ASSERT_EQ(result.exit_code, 0) << result.output;
  EXPECT_NE(result.output.find("motion VAE trained: 1 epochs"), std::string::npos) << result.output;
  EXPECT_NE(result.output.find("ETA"), std::string::npos) << result.output;

  result = test::RunCli("generator reconstruct --vae " + dir + "/vae.ckpt --dataset " + dir + "/corpus --out " + dir + "/recon");
  ASSERT_EQ(result.exit_code, 0) << result.output;
  EXPECT_NE(result.output.find("reconstruction MPJPE"), std::string::npos) << result.output;

  motion::LoadOptions load;
  const motion::Dataset real = motion::LoadHumanML3D(dir + "/corpus", load);
  const motion::Dataset recon = motion::LoadHumanML3D(dir + "/recon", load);
  ASSERT_EQ(recon.clips.size(), real.splits.at("test").size());
  for (const motion::MotionClip& clip : recon.clips) {
    const motion::MotionClip* source = real.Find(clip.id);
    ASSERT_NE(source, nullptr) << clip.id;
    EXPECT_EQ(clip.features.rows(), source->features.rows() / 4 * 4) << clip.id;
    EXPECT_EQ(clip.joints.rows(), clip.features.rows());
    ASSERT_EQ(clip.captions.size(), 1u);
    EXPECT_EQ(clip.captions.front().text, source->captions.front().text);
  }
  // No staging directory left behind.
  for (const auto& entry : fs::directory_iterator(dir)) EXPECT_EQ(entry.path().filename().string().find(".stage"), std::string::npos);

  result = test::RunCli("eval gen --dataset " + dir + "/corpus --motions " + dir + "/recon --out " + dir + "/table --replications 2");
  ASSERT_EQ(result.exit_code, 0) << result.output;
  EXPECT_NE(ReadText(dir + "/table/table1.json").find("recon"), std::string::npos);

  // An existing output directory is not replaced without --overwrite.
  result = test::RunCli("generator reconstruct --vae " + dir + "/vae.ckpt --dataset " + dir + "/corpus --out " + dir + "/recon");
  EXPECT_EQ(result.exit_code, 2) << result.output;
  EXPECT_NE(result.output.find("--overwrite"), std::string::npos) << result.output;
}

TEST(GeneratorCli, BadInputExitsTwo) {
  const std::string dir = test::TempDir();
  WriteSmallCorpus(dir, 40, 12);
  test::CliResult result = test::RunCli("generator reconstruct --vae " + dir + "/missing.ckpt --dataset " + dir + "/corpus --out " + dir + "/r");
  EXPECT_EQ(result.exit_code, 2) << result.output;
  EXPECT_NE(result.output.find("missing.ckpt"), std::string::npos) << result.output;
  result = test::RunCli("generator train-vae --dataset " + dir + "/corpus --out " + dir + "/v.ckpt --window 30");
  EXPECT_EQ(result.exit_code, 2) << result.output;
  EXPECT_NE(result.output.find("--window"), std::string::npos) << result.output;
  result = test::RunCli("generator train-vae --dataset " + dir + "/nowhere --out " + dir + "/v.ckpt");
  EXPECT_EQ(result.exit_code, 2) << result.output;
  result = test::RunCli("generator train-vae --dataset " + dir + "/corpus --out " + dir + "/v.ckpt --epochs 0");
  EXPECT_EQ(result.exit_code, 2) << result.output;
  EXPECT_FALSE(fs::exists(dir + "/r"));
}

// Every regular file under `dir`, relative path -> contents.
std::map<std::string, std::string> Tree(const std::string& dir) {
  std::map<std::string, std::string> files;
  for (const auto& entry : fs::recursive_directory_iterator(dir)) {
    if (entry.is_regular_file()) files[fs::relative(entry.path(), dir).string()] = ReadText(entry.path().string());
  }
  return files;
}

// A tiny temporal VAE trained one epoch on DIR/corpus, written to DIR/vae.ckpt.
test::CliResult TrainTinyVae(const std::string& dir) {
  return test::RunCli("generator train-vae --dataset " + dir + "/corpus --out " + dir +
                      "/vae.ckpt --epochs 1 --model-dim 32 --layers 1 --heads 2 --ff-dim 64 --latent-dim 8 --window 32 --batch 8");
}

TEST(GeneratorCli, TrainMgThenGenerateWritesFeaturesJointsLatentsAndPictures) {
  const std::string dir = test::TempDir();
  WriteSmallCorpus(dir, 60, 13);
  test::CliResult result = TrainTinyVae(dir);
  ASSERT_EQ(result.exit_code, 0) << result.output;
  result = test::RunCli("generator train-mg --vae " + dir + "/vae.ckpt --dataset " + dir + "/corpus --out " + dir +
                        "/mg.ckpt --epochs 1 --seed 1 --batch 8 --lr 1e-3 --model-dim 32 --layers 1 --text-layers 1 --heads 2 --ff-dim 64");
  ASSERT_EQ(result.exit_code, 0) << result.output;
  EXPECT_NE(result.output.find("motion generator trained: 1 epochs"), std::string::npos) << result.output;
  EXPECT_NE(result.output.find("ETA"), std::string::npos) << result.output;

  const std::string generate = "generate \"A person walks forward, then zorblaxes.\" --mg " + dir + "/mg.ckpt --n 3 --seconds 3 --seed 4 --steps 10";
  result = test::RunCli(generate + " --out " + dir + "/gen1");
  ASSERT_EQ(result.exit_code, 0) << result.output;
  EXPECT_NE(result.output.find("words without a vector (read as the unknown-word zero vector): a, zorblaxes"), std::string::npos)
      << result.output;
  for (const char* id : {"000", "001", "002"}) {
    const std::string base = dir + "/gen1/";
    const motion::NpyArray features = motion::ReadNpy(base + "new_joint_vecs/" + id + ".npy");
    EXPECT_EQ(features.shape, (std::vector<std::int64_t>{60, 263})) << "3 s at 20 fps";
    EXPECT_EQ(features.dtype, motion::NpyDType::kFloat32);
    EXPECT_TRUE(motion::MatrixFromNpy(features).allFinite());
    const motion::NpyArray joints = motion::ReadNpy(base + "new_joints/" + id + ".npy");
    EXPECT_EQ(joints.shape, (std::vector<std::int64_t>{60, 22, 3}));
    EXPECT_TRUE(motion::MatrixFromNpy(joints).allFinite());
    const motion::NpyArray latents = motion::ReadNpy(base + "latents/" + id + ".npy");
    EXPECT_EQ(latents.shape, (std::vector<std::int64_t>{15, 8})) << "one latent per 4 frames";
    EXPECT_TRUE(motion::MatrixFromNpy(latents).allFinite());
    const std::vector<motion::Caption> captions = motion::ParseCaptions(ReadText(base + "texts/" + id + ".txt"), id);
    ASSERT_EQ(captions.size(), 1u);
    EXPECT_EQ(captions.front().text, "A person walks forward, then zorblaxes.");
    const std::string svg = ReadText(base + "filmstrip/" + id + ".svg");
    EXPECT_EQ(svg.rfind("<svg", 0), 0u);
    EXPECT_NE(svg.find("<polyline"), std::string::npos);
  }
  const nlohmann::json manifest = nlohmann::json::parse(ReadText(dir + "/gen1/manifest.json"));
  EXPECT_EQ(manifest.at("text"), "A person walks forward, then zorblaxes.");
  EXPECT_EQ(manifest.at("seed"), 4);
  EXPECT_EQ(manifest.at("unknown_words"), (std::vector<std::string>{"a", "zorblaxes"}));
  ASSERT_EQ(manifest.at("samples").size(), 3u);
  EXPECT_EQ(manifest.at("samples")[0].at("frames"), 60);

  // The same seed writes the same files; another seed other motions.
  result = test::RunCli(generate + " --out " + dir + "/gen2");
  ASSERT_EQ(result.exit_code, 0) << result.output;
  EXPECT_TRUE(Tree(dir + "/gen1") == Tree(dir + "/gen2"));
  result = test::RunCli("generate \"a person jumps\" --mg " + dir + "/mg.ckpt --n 2 --seed 5 --steps 10 --out " + dir + "/gen3");
  ASSERT_EQ(result.exit_code, 0) << result.output;
  const nlohmann::json drawn = nlohmann::json::parse(ReadText(dir + "/gen3/manifest.json"));
  for (const auto& sample : drawn.at("samples")) {  // lengths drawn from the training captions
    EXPECT_GE(sample.at("frames").get<int>(), 40);
    EXPECT_LT(sample.at("frames").get<int>(), 200);
  }
  EXPECT_NE(ReadText(dir + "/gen3/new_joint_vecs/000.npy"), ReadText(dir + "/gen1/new_joint_vecs/000.npy"));

  // Bad input: exit 2, nothing written (texts without words and other bad values are refused by
  // the library as InputError: latent_diffusion_test.cpp).
  result = test::RunCli("generate \"\" --mg " + dir + "/mg.ckpt --out " + dir + "/empty");
  EXPECT_EQ(result.exit_code, 2) << result.output;
  EXPECT_NE(result.output.find("at least one word"), std::string::npos) << result.output;
  result = test::RunCli("generate \"a person walks\" --mg " + dir + "/vae.ckpt --seconds 2 --out " + dir + "/empty");
  EXPECT_EQ(result.exit_code, 2) << result.output;
  EXPECT_NE(result.output.find("not a motion generator checkpoint"), std::string::npos) << result.output;
  result = test::RunCli("generate \"a person # walks\" --mg " + dir + "/mg.ckpt --seconds 2 --out " + dir + "/empty");
  EXPECT_EQ(result.exit_code, 2) << result.output;
  EXPECT_FALSE(fs::exists(dir + "/empty"));
  result = test::RunCli(generate + " --out " + dir + "/gen1");
  EXPECT_EQ(result.exit_code, 2) << "an existing directory is kept without --overwrite";
  for (const auto& entry : fs::directory_iterator(dir)) EXPECT_EQ(entry.path().filename().string().find(".stage"), std::string::npos);

  // Fine-tuning on a small set of (caption, motion) clips in HumanML3D layout: here the generated
  // ones, as PP-Opt's backward loop will hand over refined generations.
  result = test::RunCli("generator finetune --mg " + dir + "/mg.ckpt --data " + dir + "/gen1 --out " + dir + "/tuned.ckpt --epochs 1 --batch 2");
  ASSERT_EQ(result.exit_code, 0) << result.output;
  EXPECT_NE(result.output.find("motion generator fine-tuned: 1 epochs on 3 clips"), std::string::npos) << result.output;
}

TEST(GeneratorCli, TheReadmesExampleRunsOnTheCommittedGenerator) {
  // README: rfb generate "a person walks forward" --n 4 --seed 0 --out gen (here 1 sample of 2 s).
  const std::string dir = test::TempDir();
  const test::CliResult result = test::RunCli("generate \"a person walks forward\" --mg " + test::SourcePath("data/generator/mg_quick.ckpt") +
                                              " --n 1 --seconds 2 --seed 0 --out " + dir + "/gen");
  ASSERT_EQ(result.exit_code, 0) << result.output;
  const motion::NpyArray joints = motion::ReadNpy(dir + "/gen/new_joints/000.npy");
  EXPECT_EQ(joints.shape, (std::vector<std::int64_t>{40, 22, 3})) << "2 s at 20 fps";
  EXPECT_TRUE(motion::MatrixFromNpy(joints).allFinite());
}

TEST(GeneratorCli, ATrainingKilledWithSigkillResumesToTheFileOfAStraightRun) {
  // `rfb generator train-mg` killed with SIGKILL at its first saved state (an epoch end), then
  // the same command: it resumes there and writes the checkpoint a run never stopped writes.
  const std::string dir = test::TempDir();
  WriteSmallCorpus(dir, 60, 13);
  test::CliResult result = TrainTinyVae(dir);
  ASSERT_EQ(result.exit_code, 0) << result.output;
  const std::string train = "generator train-mg --vae " + dir + "/vae.ckpt --dataset " + dir + "/corpus --epochs 4 --seed 1 --batch 8 " +
                            "--lr 1e-3 --model-dim 32 --layers 1 --text-layers 1 --heads 2 --ff-dim 64 --out ";
  ASSERT_EQ(test::RunCliAndKillWhenFileAppears(train + dir + "/killed.ckpt", dir + "/killed.log", dir + "/killed.ckpt.state"), "killed");
  result = test::RunCli(train + dir + "/killed.ckpt");
  ASSERT_EQ(result.exit_code, 0) << result.output;
  EXPECT_NE(result.output.find("resumed at epoch "), std::string::npos) << result.output;
  result = test::RunCli(train + dir + "/straight.ckpt");
  ASSERT_EQ(result.exit_code, 0) << result.output;
  EXPECT_EQ(ReadText(dir + "/killed.ckpt"), ReadText(dir + "/straight.ckpt"));
}

// MLD's global latent end to end: train-mg on a global-token VAE, then `generate` (a text and
// --dataset) writes motions of the requested length whose latents .npy are the clip's 1 x D token.
TEST(GeneratorCli, AGlobalLatentGeneratorTrainsAndGeneratesWithItsOneTokenPerMotion) {
  const std::string dir = test::TempDir();
  WriteSmallCorpus(dir, 60, 13);
  test::CliResult result =
      test::RunCli("generator train-vae --dataset " + dir + "/corpus --out " + dir +
                   "/vae.ckpt --epochs 1 --model-dim 32 --layers 1 --heads 2 --ff-dim 64 --latent-dim 16 --global-tokens 1 --window 196 --batch 8");
  ASSERT_EQ(result.exit_code, 0) << result.output;
  result = test::RunCli("generator train-mg --vae " + dir + "/vae.ckpt --dataset " + dir + "/corpus --out " + dir +
                        "/mg.ckpt --epochs 1 --seed 1 --batch 8 --lr 1e-3 --model-dim 32 --layers 1 --text-layers 1 --heads 2 --ff-dim 64");
  ASSERT_EQ(result.exit_code, 0) << result.output;
  EXPECT_NE(result.output.find("motion generator trained: 1 epochs"), std::string::npos) << result.output;

  const std::string generate = "generate \"a person walks forward\" --mg " + dir + "/mg.ckpt --n 2 --seconds 3 --seed 4 --steps 5";
  result = test::RunCli(generate + " --out " + dir + "/gen1");
  ASSERT_EQ(result.exit_code, 0) << result.output;
  for (const char* id : {"000", "001"}) {
    const std::string base = dir + "/gen1/";
    EXPECT_EQ(motion::ReadNpy(base + "new_joint_vecs/" + id + ".npy").shape, (std::vector<std::int64_t>{60, 263})) << "3 s";
    EXPECT_EQ(motion::ReadNpy(base + "new_joints/" + id + ".npy").shape, (std::vector<std::int64_t>{60, 22, 3}));
    const motion::NpyArray latents = motion::ReadNpy(base + "latents/" + id + ".npy");
    EXPECT_EQ(latents.shape, (std::vector<std::int64_t>{1, 16})) << "the one global token";
    EXPECT_TRUE(motion::MatrixFromNpy(latents).allFinite());
  }
  EXPECT_NE(ReadText(dir + "/gen1/latents/000.npy"), ReadText(dir + "/gen1/latents/001.npy"));
  const nlohmann::json manifest = nlohmann::json::parse(ReadText(dir + "/gen1/manifest.json"));
  EXPECT_EQ(manifest.at("samples")[0].at("frames"), 60);
  EXPECT_EQ(manifest.at("samples")[0].at("latent_rows"), 1);
  result = test::RunCli(generate + " --out " + dir + "/gen2");
  ASSERT_EQ(result.exit_code, 0) << result.output;
  EXPECT_EQ(ReadText(dir + "/gen1/new_joint_vecs/001.npy"), ReadText(dir + "/gen2/new_joint_vecs/001.npy")) << "same seed";
  result = test::RunCli("generate \"a person walks\" --mg " + dir + "/mg.ckpt --seconds 10 --out " + dir + "/long");
  EXPECT_EQ(result.exit_code, 2) << "200 frames are more than the VAE's window: " << result.output;
  EXPECT_NE(result.output.find("at most 196 frames"), std::string::npos) << result.output;
  EXPECT_FALSE(fs::exists(dir + "/long"));

  result = test::RunCli("generate --dataset " + dir + "/corpus --mg " + dir + "/mg.ckpt --mm-texts 2 --mm-samples 2 --steps 2 --out " + dir +
                        "/split");
  ASSERT_EQ(result.exit_code, 0) << result.output;
  const nlohmann::json split = nlohmann::json::parse(ReadText(dir + "/split/manifest.json"));
  ASSERT_FALSE(split.at("samples").empty());
  for (const auto& sample : split.at("samples")) {
    const std::string id = sample.at("id");
    EXPECT_EQ(sample.at("latent_rows"), 1);
    EXPECT_EQ(motion::ReadNpy(dir + "/split/latents/" + id + ".npy").shape, (std::vector<std::int64_t>{1, 16}));
    EXPECT_EQ(motion::ReadNpy(dir + "/split/new_joint_vecs/" + id + ".npy").shape[0], sample.at("frames").get<std::int64_t>());
  }
}

TEST(GeneratorCli, EvalGenRefusesASplitTheGeneratorTrainedOn) {
  // A tiny generator trained on a 300-clip corpus of seed 5; a 400-clip corpus of the same seed
  // has the same clips under the same ids, so its test split holds clips of that train split.
  const std::string dir = test::TempDir();
  motion::CorpusOptions options;
  options.seed = 5;
  options.clips = 300;
  motion::WriteCorpus(dir + "/c300", options);
  options.clips = 400;
  motion::WriteCorpus(dir + "/c400", options);
  test::CliResult result = test::RunCli("generator train-vae --dataset " + dir + "/c300 --out " + dir +
                                        "/vae.ckpt --epochs 1 --model-dim 32 --layers 1 --heads 2 --ff-dim 64 --latent-dim 8 --window 32 --batch 16");
  ASSERT_EQ(result.exit_code, 0) << result.output;
  result = test::RunCli("generator train-mg --vae " + dir + "/vae.ckpt --dataset " + dir + "/c300 --out " + dir +
                        "/mg.ckpt --epochs 1 --batch 16 --model-dim 32 --layers 1 --text-layers 1 --heads 2 --ff-dim 64");
  ASSERT_EQ(result.exit_code, 0) << result.output;
  for (const char* corpus : {"c300", "c400"}) {
    result = test::RunCli("generate --dataset " + dir + "/" + corpus + " --mg " + dir + "/mg.ckpt --mm-texts 0 --steps 2 --out " + dir +
                          "/gen_" + corpus);
    ASSERT_EQ(result.exit_code, 0) << result.output;
  }
  auto eval = [&](const std::string& corpus, const std::string& motions, const std::string& extra) {
    return test::RunCli("eval gen --dataset " + dir + "/" + corpus + " --motions " + motions + " --out " + dir + "/table_" + corpus +
                        " --replications 2" + extra);
  };
  result = eval("c300", dir + "/gen_c300", "");
  EXPECT_EQ(result.exit_code, 0) << "its own test split is disjoint from its training clips: " << result.output;

  result = eval("c400", dir + "/gen_c400", "");
  EXPECT_EQ(result.exit_code, 2) << result.output;
  EXPECT_NE(result.output.find("are clips the generator " + dir + "/mg.ckpt was trained on"), std::string::npos) << result.output;
  EXPECT_FALSE(fs::exists(dir + "/table_c400/table1.json"));
  result = eval("c400", dir + "/gen_c400", " --allow-overlap");
  ASSERT_EQ(result.exit_code, 0) << result.output;
  EXPECT_NE(ReadText(dir + "/table_c400/table1.md").find("was trained on; these numbers are not a held-out evaluation"), std::string::npos);

  // A manifest naming a checkpoint that is not there cannot show the split clean: refused too.
  fs::rename(dir + "/mg.ckpt", dir + "/moved.ckpt");
  result = eval("c300", dir + "/gen_c300", "");
  EXPECT_EQ(result.exit_code, 2) << result.output;
  EXPECT_NE(result.output.find("is not there"), std::string::npos) << result.output;
}

}  // namespace
}  // namespace rfb::generator
