#include "sim/mujoco/mujoco_simulator.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <mutex>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "sim/util/error.h"

namespace rfb::sim {
namespace {

constexpr double kDivergedSpeed = 1e4;   // |qvel| entry beyond which a state has exploded
constexpr const char* kModelFileName = "rfb_model.xml";

// The warnings MuJoCo raises when it meets a bad state: it then resets mjData to qpos0 and carries
// on, so a caller that watched qpos alone would see a "recovered" robot.
constexpr int kBadStateWarnings[3] = {mjWARN_BADQPOS, mjWARN_BADQVEL, mjWARN_BADQACC};

void ThrowMujocoError(const char* message) { throw std::runtime_error(std::string("MuJoCo error: ") + message); }
void IgnoreMujocoWarning(const char*) {}  // the counters in mjData::warning are checked instead

// MuJoCo's default error handler exits the process and its warning handler writes
// MUJOCO_LOG.TXT into the working directory; install ours unless the program has its own.
void InstallMujocoHandlers() {
  static std::once_flag once;
  std::call_once(once, [] {
    if (mju_user_error == nullptr) mju_user_error = ThrowMujocoError;
    if (mju_user_warning == nullptr) mju_user_warning = IgnoreMujocoWarning;
  });
}

std::mutex& LoaderMutex() {  // the 2.2.2 XML loader keeps global parser state
  static std::mutex mutex;
  return mutex;
}

// A model text compiles to the same mjModel every time; compiling (mesh convex hulls above all)
// costs far more than copying, and episodes, scenarios and benchmarks build many simulators of
// one model. Keeps the last few compiled models, keyed by the full text and the asset bytes.
class CompiledModelCache {
 public:
  ~CompiledModelCache() {
    for (auto& entry : entries_) mj_deleteModel(entry.second);
  }
  static std::string Key(const MjcfDocument& document) {
    std::string key = document.xml;
    for (const auto& [name, bytes] : document.assets) {
      uint64_t hash = 1469598103934665603ull;  // FNV-1a
      for (unsigned char c : bytes) hash = (hash ^ c) * 1099511628211ull;
      key += '\n' + name + ' ' + std::to_string(bytes.size()) + ' ' + std::to_string(hash);
    }
    return key;
  }
  mjModel* CopyOf(const std::string& key) {
    std::lock_guard<std::mutex> lock(mutex_);
    for (auto& entry : entries_)
      if (entry.first == key) return mj_copyModel(nullptr, entry.second);
    return nullptr;
  }
  void Insert(const std::string& key, const mjModel* model) {
    std::lock_guard<std::mutex> lock(mutex_);
    if (entries_.size() >= kCapacity) {
      mj_deleteModel(entries_.front().second);
      entries_.erase(entries_.begin());
    }
    entries_.emplace_back(key, mj_copyModel(nullptr, model));
  }

 private:
  static constexpr size_t kCapacity = 8;
  std::mutex mutex_;
  std::vector<std::pair<std::string, mjModel*>> entries_;
};

CompiledModelCache& ModelCache() {
  static CompiledModelCache cache;
  return cache;
}

mjModel* CompileDocumentUncached(const MjcfDocument& document, const std::string& source);

mjModel* CompileDocument(const MjcfDocument& document, const std::string& source) {
  const std::string key = CompiledModelCache::Key(document);
  if (mjModel* copy = ModelCache().CopyOf(key)) return copy;
  mjModel* m = CompileDocumentUncached(document, source);
  ModelCache().Insert(key, m);
  return m;
}

mjModel* CompileDocumentUncached(const MjcfDocument& document, const std::string& source) {
  auto vfs = std::make_unique<mjVFS>();  // ~2 MB of name tables: keep it off the stack
  mj_defaultVFS(vfs.get());
  auto add = [&](const std::string& name, const std::string& bytes) {
    if (mj_makeEmptyFileVFS(vfs.get(), name.c_str(), static_cast<int>(bytes.size())) != 0)
      throw std::runtime_error("MuJoCo VFS: cannot add " + name);
    const int index = mj_findFileVFS(vfs.get(), name.c_str());
    std::memcpy(vfs->filedata[index], bytes.data(), bytes.size());
  };
  add(kModelFileName, document.xml);
  for (const auto& [name, bytes] : document.assets) add(name, bytes);
  char error[1024] = "";
  mjModel* m = nullptr;
  {
    std::lock_guard<std::mutex> lock(LoaderMutex());
    m = mj_loadXML(kModelFileName, vfs.get(), error, sizeof(error));
  }
  mj_deleteVFS(vfs.get());
  if (m == nullptr) throw InputError(source + ": MuJoCo 2.2.2 rejected the model: " + error);
  return m;
}

}  // namespace

MujocoSimulator::MujocoSimulator(const RobotModel& model, const SimulatorOptions& options)
    : model_(model), options_(options) {
  InstallMujocoHandlers();
  MjcfWriterOptions writer;
  writer.timestep = options.timestep;
  writer.gravity = options.gravity;
  writer.ground_plane = options.ground_plane;
  writer.ground_friction = options.ground_friction;
  writer.self_collision = options.self_collision;
  writer.fixed_base = options.fixed_base;
  writer.collision_geoms_only = true;
  document_ = WriteMjcf(model_, writer);
  m_ = CompileDocument(document_, model_.source_file.empty() ? model_.name : model_.source_file);
  d_ = mj_makeData(m_);
  if (d_ == nullptr) {
    mj_deleteModel(m_);
    throw std::runtime_error("MuJoCo: cannot allocate mjData");
  }
  if (m_->nbody != static_cast<int>(document_.body_of_mj_body.size()) ||
      m_->njnt != static_cast<int>(document_.joint_of_mj_joint.size()) ||
      m_->ngeom != static_cast<int>(document_.geom_of_mj_geom.size())) {
    mj_deleteData(d_);
    mj_deleteModel(m_);
    throw std::logic_error("MuJoCo backend: compiled element counts differ from the written model");
  }

  for (int jm = 0; jm < m_->njnt; ++jm) {
    const Joint& j = model_.joints[document_.joint_of_mj_joint[jm]];
    qpos_map_.push_back({j.qpos_address, m_->jnt_qposadr[jm], j.qpos_size()});
    qvel_map_.push_back({j.dof_address, m_->jnt_dofadr[jm], j.dof_size()});
  }
  mj_body_of_model_body_.assign(model_.bodies.size(), -1);
  for (int bm = 0; bm < m_->nbody; ++bm) mj_body_of_model_body_[document_.body_of_mj_body[bm]] = bm;

  if (options.fixed_base) {
    const int root = FreeJointRootBody(model_);
    if (root >= 0) {
      welded_root_ = mj_body_of_model_body_[root];
      const Joint& free = model_.joints[model_.bodies[root].joints.front()];
      free_qpos_address_ = free.qpos_address;
      free_dof_address_ = free.dof_address;
    }
  }
  Reset(model_.ReferenceQpos(), VecX());
}

MujocoSimulator::~MujocoSimulator() {
  mj_deleteData(d_);
  mj_deleteModel(m_);
}

void MujocoSimulator::SetState(const VecX& qpos, const VecX& qvel) {
  if (qpos.size() != model_.nq()) throw std::invalid_argument("Reset: qpos has size " + std::to_string(qpos.size()) + ", expected " + std::to_string(model_.nq()));
  if (qvel.size() != 0 && qvel.size() != model_.nv()) throw std::invalid_argument("Reset: qvel has size " + std::to_string(qvel.size()) + ", expected " + std::to_string(model_.nv()));
  if (welded_root_ >= 0) {
    for (int k = 0; k < 3; ++k) m_->body_pos[3 * welded_root_ + k] = qpos[free_qpos_address_ + k];
    Eigen::Vector4d q = qpos.segment<4>(free_qpos_address_ + 3);
    if (q.norm() > 0.0) q.normalize();
    for (int k = 0; k < 4; ++k) m_->body_quat[4 * welded_root_ + k] = q[k];
  }
  for (const Segment& s : qpos_map_)
    for (int k = 0; k < s.size; ++k) d_->qpos[s.mj_address + k] = qpos[s.model_address + k];
  for (const Segment& s : qvel_map_)
    for (int k = 0; k < s.size; ++k) d_->qvel[s.mj_address + k] = qvel.size() ? qvel[s.model_address + k] : 0.0;
}

void MujocoSimulator::Reset(const VecX& qpos, const VecX& qvel) {
  mj_resetData(m_, d_);
  applied_ = VecX::Zero(model_.nv());
  SetState(qpos, qvel);
  ForwardKeepingQpos();
  mju_zero(d_->qacc_warmstart, m_->nv);
  derived_current_ = true;
}

void MujocoSimulator::SetJointTorques(const VecX& tau) {
  if (tau.size() != model_.nv()) throw std::invalid_argument("SetJointTorques: size " + std::to_string(tau.size()) + ", expected " + std::to_string(model_.nv()));
  for (const Joint& j : model_.joints) {
    if (j.type != JointType::kFree) continue;
    for (int k = 0; k < 6; ++k)
      if (tau[j.dof_address + k] != 0.0) throw std::invalid_argument("SetJointTorques: the free joint '" + j.name + "' must not be driven");
  }
  for (const Segment& s : qvel_map_)
    for (int k = 0; k < s.size; ++k) d_->qfrc_applied[s.mj_address + k] = tau[s.model_address + k];
}

StepStatus MujocoSimulator::CheckState(const int warnings_before[3]) const {
  for (int w = 0; w < 3; ++w)
    if (d_->warning[kBadStateWarnings[w]].number != warnings_before[w]) return StepStatus::kNonFinite;
  if (d_->warning[mjWARN_CONTACTFULL].number > 0 || d_->warning[mjWARN_CNSTRFULL].number > 0)
    throw std::runtime_error("MuJoCo backend: contact or constraint buffer full (contacts would be dropped)");
  bool diverged = false;
  for (int i = 0; i < m_->nq; ++i)
    if (!std::isfinite(d_->qpos[i])) return StepStatus::kNonFinite;
  for (int i = 0; i < m_->nv; ++i) {
    if (!std::isfinite(d_->qvel[i])) return StepStatus::kNonFinite;
    if (std::abs(d_->qvel[i]) > kDivergedSpeed) diverged = true;
  }
  return diverged ? StepStatus::kDiverged : StepStatus::kOk;
}

StepStatus MujocoSimulator::Step(int n) {
  for (int i = 0; i < n; ++i) {
    int before[3];
    for (int w = 0; w < 3; ++w) before[w] = d_->warning[kBadStateWarnings[w]].number;
    mj_step(m_, d_);
    derived_current_ = false;
    // What MuJoCo applied: the generalized forces it integrated with (qfrc_applied is an input
    // it keeps; qfrc_actuator is zero unless the compiled model has actuators).
    for (const Segment& seg : qvel_map_)
      for (int k = 0; k < seg.size; ++k)
        applied_[seg.model_address + k] = d_->qfrc_applied[seg.mj_address + k] + d_->qfrc_actuator[seg.mj_address + k];
    const StepStatus status = CheckState(before);
    if (status != StepStatus::kOk) return status;
  }
  return StepStatus::kOk;
}

VecX MujocoSimulator::qpos() const {
  VecX q = VecX::Zero(model_.nq());
  for (const Segment& s : qpos_map_)
    for (int k = 0; k < s.size; ++k) q[s.model_address + k] = d_->qpos[s.mj_address + k];
  if (welded_root_ >= 0) {
    for (int k = 0; k < 3; ++k) q[free_qpos_address_ + k] = m_->body_pos[3 * welded_root_ + k];
    for (int k = 0; k < 4; ++k) q[free_qpos_address_ + 3 + k] = m_->body_quat[4 * welded_root_ + k];
  }
  return q;
}

VecX MujocoSimulator::qvel() const {
  VecX v = VecX::Zero(model_.nv());
  for (const Segment& s : qvel_map_)
    for (int k = 0; k < s.size; ++k) v[s.model_address + k] = d_->qvel[s.mj_address + k];
  return v;
}

// mj_forward, leaving qpos bit for bit as set (see UpdateDerivedQuantities).
void MujocoSimulator::ForwardKeepingQpos() {
  qpos_scratch_.assign(d_->qpos, d_->qpos + m_->nq);
  mj_forward(m_, d_);
  std::copy(qpos_scratch_.begin(), qpos_scratch_.end(), d_->qpos);
}

// After mj_step, mjData's kinematics belong to the state before the integration; bring the ones
// the getters read up to date (mj_step recomputes all of them, so this never changes a rollout).
void MujocoSimulator::UpdateDerivedQuantities() const {
  if (derived_current_) return;
  // mj_kinematics normalises the quaternions in qpos in place; a second normalisation before the
  // next step would change their last bits, so the rollout would depend on who asked what.
  std::vector<mjtNum>& saved = qpos_scratch_;
  saved.assign(d_->qpos, d_->qpos + m_->nq);
  mj_kinematics(m_, d_);
  mj_comPos(m_, d_);
  mj_comVel(m_, d_);
  mj_crb(m_, d_);
  mj_energyPos(m_, d_);
  mj_energyVel(m_, d_);
  std::copy(saved.begin(), saved.end(), d_->qpos);
  derived_current_ = true;
}

BodyState MujocoSimulator::body_state(int body) const {
  if (body < 0 || body >= static_cast<int>(model_.bodies.size())) throw std::out_of_range("body_state: no body " + std::to_string(body));
  UpdateDerivedQuantities();
  const int b = mj_body_of_model_body_[body];
  BodyState state;
  state.pos = Vec3(d_->xpos[3 * b], d_->xpos[3 * b + 1], d_->xpos[3 * b + 2]);
  state.quat = Quat(d_->xquat[4 * b], d_->xquat[4 * b + 1], d_->xquat[4 * b + 2], d_->xquat[4 * b + 3]);
  // cvel = [angular; linear] of the body, the linear part taken at its tree's centre of mass.
  const mjtNum* cvel = d_->cvel + 6 * b;
  state.ang_vel = Vec3(cvel[0], cvel[1], cvel[2]);
  const mjtNum* com = d_->subtree_com + 3 * m_->body_rootid[b];
  const Vec3 offset = state.pos - Vec3(com[0], com[1], com[2]);
  state.lin_vel = Vec3(cvel[3], cvel[4], cvel[5]) + state.ang_vel.cross(offset);
  return state;
}

std::vector<GroundContact> MujocoSimulator::ground_contacts() const {
  std::vector<GroundContact> contacts;
  const int ground = document_.ground_mj_geom;
  if (ground < 0) return contacts;
  for (int i = 0; i < d_->ncon; ++i) {
    const mjContact& c = d_->contact[i];
    if (c.geom1 != ground && c.geom2 != ground) continue;
    const int other = c.geom1 == ground ? c.geom2 : c.geom1;
    GroundContact contact;
    contact.body = document_.body_of_mj_body[m_->geom_bodyid[other]];
    contact.pos = Vec3(c.pos[0], c.pos[1], c.pos[2]);
    if (c.efc_address >= 0) {
      mjtNum force[6];
      mj_contactForce(m_, d_, i, force);  // contact frame: force[0] along the normal
      contact.normal_force = std::max(0.0, static_cast<double>(force[0]));
    }
    contacts.push_back(contact);
  }
  return contacts;
}

double MujocoSimulator::mechanical_energy() const {
  UpdateDerivedQuantities();
  return d_->energy[0] + d_->energy[1];
}

SimState MujocoSimulator::SaveState() const {
  SimState state;
  state.time = d_->time;
  state.qpos = qpos();
  state.qvel = qvel();
  const int nv = m_->nv, na = m_->na;
  state.engine_data.resize(2 * nv + na);
  std::copy_n(d_->qacc_warmstart, nv, state.engine_data.begin());
  std::copy_n(d_->qfrc_applied, nv, state.engine_data.begin() + nv);
  std::copy_n(d_->act, na, state.engine_data.begin() + 2 * nv);
  return state;
}

void MujocoSimulator::RestoreState(const SimState& state) {
  const int nv = m_->nv, na = m_->na;
  if (state.engine_data.size() != static_cast<size_t>(2 * nv + na) || state.qvel.size() != model_.nv())
    throw std::invalid_argument("RestoreState: the state was not saved by this MuJoCo simulator");
  SetState(state.qpos, state.qvel);
  d_->time = state.time;
  std::copy_n(state.engine_data.begin() + nv, nv, d_->qfrc_applied);
  std::copy_n(state.engine_data.begin() + 2 * nv, na, d_->act);
  ForwardKeepingQpos();
  std::copy_n(state.engine_data.begin(), nv, d_->qacc_warmstart);
  derived_current_ = true;
}

std::unique_ptr<Simulator> MakeMujocoSimulator(const RobotModel& model, const SimulatorOptions& options) {
  return std::make_unique<MujocoSimulator>(model, options);
}

}  // namespace rfb::sim
