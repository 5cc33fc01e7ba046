#include "methods/retarget/reference_library.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <unistd.h>

#include "methods/motion/npy.h"
#include "methods/retarget/reference_file.h"
#include "sim/env/toml_reader.h"
#include "sim/util/atomic_file.h"
#include "sim/util/error.h"

namespace rfb::retarget {
namespace {

namespace fs = std::filesystem;

const motion::NpyArray& Field(const std::map<std::string, motion::NpyArray>& arrays, const std::string& name, const std::string& path) {
  const auto it = arrays.find(name);
  if (it == arrays.end()) throw InputError(path + ": field '" + name + "' missing (an mjlab/BeyondMimic motion file has it)");
  return it->second;
}

sim::RowMatrix Matrix(const std::map<std::string, motion::NpyArray>& arrays, const std::string& name, const std::string& path) {
  return motion::MatrixFromNpy(Field(arrays, name, path), path + ":" + name);
}

}  // namespace

sim::ReferenceClip LoadReferenceNpz(const std::string& path, const sim::RobotModel& model) {
  const std::map<std::string, motion::NpyArray> arrays = motion::ReadNpz(path);
  sim::ReferenceClip clip;
  clip.source = path;
  clip.name = fs::path(path).stem().string();
  const motion::NpyArray& fps = Field(arrays, "fps", path);
  if (fps.NumElements() != 1) throw InputError(path + ":fps: expected one number");
  clip.fps = fps.ValueAsDouble(0);
  clip.joint_pos = Matrix(arrays, "joint_pos", path);
  clip.joint_vel = Matrix(arrays, "joint_vel", path);
  clip.body_pos_w = Matrix(arrays, "body_pos_w", path);
  clip.body_quat_w = Matrix(arrays, "body_quat_w", path);
  clip.body_lin_vel_w = Matrix(arrays, "body_lin_vel_w", path);
  clip.body_ang_vel_w = Matrix(arrays, "body_ang_vel_w", path);
  if (arrays.count("joint_names")) {
    clip.joint_names = NamesFromNpy(arrays.at("joint_names"), path + ":joint_names");
  } else {
    for (const sim::Joint& j : model.joints)
      if (j.type == sim::JointType::kHinge) clip.joint_names.push_back(j.name);
  }
  if (arrays.count("body_names")) {
    clip.body_names = NamesFromNpy(arrays.at("body_names"), path + ":body_names");
  } else {
    for (size_t b = 1; b < model.bodies.size(); ++b) clip.body_names.push_back(model.bodies[b].name);
  }
  clip.human_clip = clip.name;
  clip.human_fps = 20.0;
  sim::ValidateReferenceClip(clip);
  return clip;
}

std::map<std::string, std::string> ReadCategories(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw InputError(path + ": cannot read the categories file");
  std::map<std::string, std::string> categories;
  std::string line;
  for (int number = 1; std::getline(in, line); ++number) {
    std::istringstream fields(line);
    std::string id, category, extra;
    if (!(fields >> id)) continue;  // blank line
    if (!(fields >> category) || (fields >> extra)) ThrowInputError(path, number, "expected \"<id> <category>\"");
    categories[id] = category;
  }
  return categories;
}

std::vector<sim::ReferenceClip> LoadReferenceLibrary(const std::string& dir, const sim::RobotModel& model,
                                                     const std::vector<std::string>& ids, const std::string& categories) {
  fs::path folder(dir);
  if (fs::is_directory(folder / "motions")) folder /= "motions";
  if (!fs::is_directory(folder)) throw InputError(dir + ": no such folder of reference clips");
  std::vector<std::string> files;
  for (const auto& entry : fs::directory_iterator(folder))
    if (entry.is_regular_file() && entry.path().extension() == ".npz") files.push_back(entry.path().string());
  std::sort(files.begin(), files.end());
  if (!ids.empty()) {
    std::vector<std::string> chosen;
    for (const std::string& id : ids) {
      const std::string file = (folder / (id + ".npz")).string();
      if (!fs::exists(file)) throw InputError(dir + ": no reference clip '" + id + "' (" + file + ")");
      chosen.push_back(file);
    }
    files = chosen;
  }
  if (files.empty()) throw InputError(dir + ": holds no .npz reference clips");
  const std::map<std::string, std::string> category_of = categories.empty() ? std::map<std::string, std::string>() : ReadCategories(categories);
  std::vector<sim::ReferenceClip> clips;
  for (const std::string& file : files) {
    sim::ReferenceClip clip = LoadReferenceNpz(file, model);
    const auto it = category_of.find(clip.name);
    if (it != category_of.end()) clip.category = it->second;
    clips.push_back(std::move(clip));
  }
  return clips;
}

std::vector<sim::ReferenceClip> LoadReferencesFromConfig(const std::string& config_path, const sim::RobotModel& model) {
  const toml::table root = sim::ParseTomlFile(config_path);
  const fs::path base = fs::path(config_path).parent_path();
  auto resolve = [&](const std::string& p) { return p.empty() || fs::path(p).is_absolute() ? p : (base / p).lexically_normal().string(); };
  auto load_source = [&](const toml::table& table, const std::string& prefix) {
    sim::TomlTableReader r(table, config_path, prefix);
    std::string motions, categories, ids_file;
    std::vector<std::string> ids;
    if (!r.String("motions", &motions)) throw InputError(r.WhereOf(table, "motions") + ": expected the folder of reference clips");
    r.Strings("ids", &ids);
    r.String("ids_file", &ids_file);
    r.String("categories", &categories);
    r.RejectUnknown({"motions", "ids", "ids_file", "categories"});
    if (!ids_file.empty()) {  // one id per line
      std::ifstream in(resolve(ids_file));
      if (!in) throw InputError(r.WhereOf(table, "ids_file") + ": cannot read " + resolve(ids_file));
      for (std::string id; std::getline(in, id);)
        if (id.find_first_not_of(" \t\r") != std::string::npos) ids.push_back(id.substr(0, id.find_last_not_of(" \t\r") + 1));
    }
    return LoadReferenceLibrary(resolve(motions), model, ids, resolve(categories));
  };
  const toml::node* node = root.get("references");
  if (const toml::table* table = node ? node->as_table() : nullptr) return load_source(*table, "references");
  const toml::array* sources = node ? node->as_array() : nullptr;
  if (!sources || sources->empty() || !sources->is_array_of_tables())
    throw InputError(config_path + ": [references] or [[references]]: expected (motions = \"folder of .npz reference clips\")");
  // [[references]]: several sources (e.g. a synthetic corpus and real mocap), concatenated in order.
  std::vector<sim::ReferenceClip> clips;
  std::set<std::string> names;
  for (size_t k = 0; k < sources->size(); ++k) {
    const std::string prefix = "references[" + std::to_string(k) + "]";
    for (sim::ReferenceClip& clip : load_source(*sources->get(k)->as_table(), prefix)) {
      if (!names.insert(clip.name).second)
        throw InputError(config_path + ": " + prefix + ": clip '" + clip.name + "' is also in an earlier source (clip ids must be unique)");
      clips.push_back(std::move(clip));
    }
  }
  return clips;
}

sim::ReferenceClip ImportG1Csv(const std::string& path, double fps, const sim::RobotModel& model, double output_fps) {
  if (!(fps > 0.0)) throw InputError("--fps: expected a positive frame rate");
  int root_qpos = -1;
  std::vector<int> hinge_qpos;
  for (const sim::Joint& j : model.joints) {
    if (j.type == sim::JointType::kFree && root_qpos < 0) root_qpos = j.qpos_address;
    if (j.type == sim::JointType::kHinge) hinge_qpos.push_back(j.qpos_address);
  }
  if (root_qpos < 0) throw InputError(path + ": the model has no free joint for the CSV's root pose");
  const int columns = 7 + static_cast<int>(hinge_qpos.size());
  std::ifstream in(path);
  if (!in) throw InputError(path + ": cannot read");
  std::vector<std::vector<double>> rows;
  std::string line;
  for (int number = 1; std::getline(in, line); ++number) {
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    std::vector<double> row;
    std::stringstream cells(line);
    std::string cell;
    while (std::getline(cells, cell, ',')) {
      char* end = nullptr;
      const double v = std::strtod(cell.c_str(), &end);
      if (end == cell.c_str() || !std::isfinite(v))
        ThrowInputError(path, number, "column " + std::to_string(row.size() + 1) + ": expected a number, found '" + cell + "'");
      row.push_back(v);
    }
    if (static_cast<int>(row.size()) != columns)
      ThrowInputError(path, number, "expected " + std::to_string(columns) + " columns (x, y, z, qx, qy, qz, qw and " +
                                        std::to_string(hinge_qpos.size()) + " joint angles), found " + std::to_string(row.size()));
    rows.push_back(std::move(row));
  }
  if (rows.size() < 2) throw InputError(path + ": expected at least 2 frames");
  // Resample to the output rate: times k / output_fps inside the clip.
  const double duration = (static_cast<double>(rows.size()) - 1.0) / fps;
  const int frames = static_cast<int>(std::floor(duration * output_fps + 1e-9)) + 1;
  const sim::VecX q0 = model.ReferenceQpos();
  sim::RowMatrix qpos(frames, model.nq());
  for (int k = 0; k < frames; ++k) {
    const double x = std::min(k / output_fps * fps, static_cast<double>(rows.size() - 1));
    const int a = static_cast<int>(std::floor(x)), b = std::min(a + 1, static_cast<int>(rows.size()) - 1);
    const double w = x - a;
    const std::vector<double>& ra = rows[a];
    const std::vector<double>& rb = rows[b];
    qpos.row(k) = q0.transpose();
    for (int i = 0; i < 3; ++i) qpos(k, root_qpos + i) = (1.0 - w) * ra[i] + w * rb[i];
    const sim::Quat qa(ra[6], ra[3], ra[4], ra[5]), qb(rb[6], rb[3], rb[4], rb[5]);  // the CSV is xyzw
    if (std::abs(qa.norm() - 1.0) > 1e-2 || std::abs(qb.norm() - 1.0) > 1e-2)
      throw InputError(path + ": frame " + std::to_string(a + 1) + ": the root quaternion (columns 4-7) is not a unit quaternion");
    const sim::Quat q = qa.normalized().slerp(w, qb.normalized());
    qpos.row(k).segment<4>(root_qpos + 3) << q.w(), q.x(), q.y(), q.z();
    for (size_t j = 0; j < hinge_qpos.size(); ++j) qpos(k, hinge_qpos[j]) = (1.0 - w) * ra[7 + j] + w * rb[7 + j];
  }
  sim::ReferenceClip clip = sim::ReferenceClipFromQpos(model, qpos, output_fps, fs::path(path).stem().string());
  clip.source = path;
  return clip;
}

void WriteReferenceClipNpz(const std::string& path, const sim::ReferenceClip& clip) {
  using motion::NpyDType;
  const std::int64_t T = clip.frames(), B = static_cast<std::int64_t>(clip.body_names.size());
  std::map<std::string, motion::NpyArray> arrays;
  motion::NpyArray fps;
  fps.dtype = NpyDType::kFloat64;
  fps.shape = {1};
  fps.floats = {clip.fps};
  arrays["fps"] = fps;
  arrays["joint_pos"] = motion::NpyFromMatrix(clip.joint_pos, NpyDType::kFloat32);
  arrays["joint_vel"] = motion::NpyFromMatrix(clip.joint_vel, NpyDType::kFloat32);
  arrays["body_pos_w"] = motion::NpyFromMatrix(clip.body_pos_w, NpyDType::kFloat32, {T, B, 3});
  arrays["body_quat_w"] = motion::NpyFromMatrix(clip.body_quat_w, NpyDType::kFloat32, {T, B, 4});
  arrays["body_lin_vel_w"] = motion::NpyFromMatrix(clip.body_lin_vel_w, NpyDType::kFloat32, {T, B, 3});
  arrays["body_ang_vel_w"] = motion::NpyFromMatrix(clip.body_ang_vel_w, NpyDType::kFloat32, {T, B, 3});
  arrays["joint_names"] = NamesArray(clip.joint_names);
  arrays["body_names"] = NamesArray(clip.body_names);
  const std::string tmp = path + ".tmp" + std::to_string(::getpid());
  try {
    motion::WriteNpz(tmp, arrays);
    fs::rename(tmp, path);
  } catch (...) {
    std::error_code ignored;
    fs::remove(tmp, ignored);
    throw;
  }
}

}  // namespace rfb::retarget
