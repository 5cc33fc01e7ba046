#include "sim/mesh/mesh.h"

#include <assimp/Importer.hpp>
#include <assimp/postprocess.h>
#include <assimp/scene.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <memory>
#include <filesystem>

#include "sim/util/error.h"

namespace rfb::sim {
namespace {

constexpr double kMinVal = 1e-15;  // MuJoCo's mjMINVAL
constexpr double kEps = 1e-14;     // MuJoCo's mjEPS

[[noreturn]] void Fail(const std::string& where, const std::string& message) {
  throw InputError(where + ": " + message);
}

// Merges vertices with exactly equal coordinates (-0 and +0 are the same position), as MuJoCo
// does for STL files. Open addressing with the coordinates stored in the slots, so that a lookup
// touches one cache line: fast for the ~10^6 vertices of a full robot's meshes.
class VertexMerger {
 public:
  VertexMerger(std::vector<Eigen::Vector3f>* vertices, size_t expected) : vertices_(vertices) {
    size_t capacity = 16;
    while (capacity < 2 * expected) capacity *= 2;
    slots_.assign(capacity, Slot{});
    vertices_->reserve(expected);
  }
  int Add(float x, float y, float z) {
    if (x == 0.0f) x = 0.0f;  // fold -0 into +0
    if (y == 0.0f) y = 0.0f;
    if (z == 0.0f) z = 0.0f;
    if (2 * (vertices_->size() + 1) > slots_.size()) Grow();
    const size_t mask = slots_.size() - 1;
    for (size_t i = Hash(x, y, z) & mask;; i = (i + 1) & mask) {
      Slot& slot = slots_[i];
      if (slot.index < 0) {
        slot = Slot{x, y, z, static_cast<int>(vertices_->size())};
        vertices_->emplace_back(x, y, z);
        return slot.index;
      }
      if (slot.x == x && slot.y == y && slot.z == z) return slot.index;
    }
  }

 private:
  struct Slot {
    float x = 0, y = 0, z = 0;
    int index = -1;
  };
  static size_t Hash(float x, float y, float z) {
    uint32_t b[3];
    std::memcpy(&b[0], &x, 4);
    std::memcpy(&b[1], &y, 4);
    std::memcpy(&b[2], &z, 4);
    uint64_t h = (static_cast<uint64_t>(b[0]) << 32 | b[1]) * 0x9E3779B97F4A7C15ull;
    h ^= (h >> 32) ^ (static_cast<uint64_t>(b[2]) * 0xC2B2AE3D27D4EB4Full);
    return static_cast<size_t>(h ^ (h >> 29));
  }
  void Grow() {
    std::vector<Slot> old(slots_.size() * 2);
    slots_.swap(old);
    const size_t mask = slots_.size() - 1;
    for (const Slot& s : old) {
      if (s.index < 0) continue;
      size_t i = Hash(s.x, s.y, s.z) & mask;
      while (slots_[i].index >= 0) i = (i + 1) & mask;
      slots_[i] = s;
    }
  }
  std::vector<Eigen::Vector3f>* vertices_;
  std::vector<Slot> slots_;
};

// The file's bytes in one read (meshes are large; stream buffering costs more than the parse).
struct FileBytes {
  std::unique_ptr<char[]> data;  // not zero-filled: it is overwritten at once
  size_t size = 0;
};
FileBytes ReadWholeFile(const std::string& path) {
  std::unique_ptr<std::FILE, int (*)(std::FILE*)> f(std::fopen(path.c_str(), "rb"), &std::fclose);
  if (!f) Fail(path, "cannot open mesh file");
  if (std::fseek(f.get(), 0, SEEK_END) != 0) Fail(path, "cannot read mesh file");
  const long size = std::ftell(f.get());
  if (size < 0 || std::fseek(f.get(), 0, SEEK_SET) != 0) Fail(path, "cannot read mesh file");
  FileBytes bytes{std::unique_ptr<char[]>(new char[static_cast<size_t>(size) + 1]), static_cast<size_t>(size)};
  if (size > 0 && std::fread(bytes.data.get(), 1, bytes.size, f.get()) != bytes.size) Fail(path, "cannot read mesh file");
  return bytes;
}

// Binary STL: 80-byte header, uint32 triangle count, 50 bytes per triangle. Recognised by its
// exact size (the header of many binary files starts with "solid" too). Returns false when the
// buffer is not a binary STL.
bool ParseBinaryStl(const FileBytes& bytes, TriangleMesh* mesh) {
  if (bytes.size < 84) return false;
  const char* data = bytes.data.get();
  uint32_t count = 0;
  std::memcpy(&count, data + 80, 4);
  if (count == 0 || 84 + 50 * static_cast<uint64_t>(count) != bytes.size) return false;
  mesh->faces.reserve(count);
  VertexMerger merger(&mesh->vertices, count / 2 + 3);
  const char* p = data + 84;
  for (uint32_t t = 0; t < count; ++t, p += 50) {
    float xyz[9];
    std::memcpy(xyz, p + 12, sizeof(xyz));  // skip the stored normal
    Eigen::Vector3i face;
    for (int k = 0; k < 3; ++k) {
      if (!std::isfinite(xyz[3 * k]) || !std::isfinite(xyz[3 * k + 1]) || !std::isfinite(xyz[3 * k + 2]))
        throw InputError("non-finite vertex");
      face[k] = merger.Add(xyz[3 * k], xyz[3 * k + 1], xyz[3 * k + 2]);
    }
    mesh->faces.push_back(face);
  }
  return true;
}

// Area, unit normal and centroid of a triangle, with MuJoCo's mix of float and double
// arithmetic (float sums and differences of the float vertices, double products), so that the
// results agree with libmujoco to the last bits wherever possible.
double AreaNormalCenter(const float* v1, const float* v2, const float* v3, double normal[3],
                        double center[3]) {
  for (int i = 0; i < 3; ++i) center[i] = (v1[i] + v2[i] + v3[i]) / 3;
  const double b[3] = {v2[0] - v1[0], v2[1] - v1[1], v2[2] - v1[2]};
  const double c[3] = {v3[0] - v1[0], v3[1] - v1[1], v3[2] - v1[2]};
  normal[0] = b[1] * c[2] - b[2] * c[1];
  normal[1] = b[2] * c[0] - b[0] * c[2];
  normal[2] = b[0] * c[1] - b[1] * c[0];
  const double len = std::sqrt(normal[0] * normal[0] + normal[1] * normal[1] + normal[2] * normal[2]);
  if (len < kMinVal) return 0.0;  // degenerate triangle: no area, no volume
  for (int i = 0; i < 3; ++i) normal[i] /= len;
  return len / 2;
}

double Dot3(const double* a, const double* b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

// Second moments sum_k v_a v_b of a tetrahedron (origin, D, E, F) per unit volume times 20, the
// standard closed form; evaluated in float like MuJoCo so the sums round the same way.
float TetraMoment(const float* D, const float* E, const float* F, int a, int b) {
  return 2 * (D[a] * D[b] + E[a] * E[b] + F[a] * F[b]) + D[a] * E[b] + D[b] * E[a] + D[a] * F[b] +
         D[b] * F[a] + E[a] * F[b] + E[b] * F[a];
}

}  // namespace

TriangleMesh ReadMeshFile(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) Fail(path, "mesh file not found");
  if (!std::filesystem::is_regular_file(path, ec)) Fail(path, "mesh path is not a regular file");

  // Binary STL, by far the most common robot mesh format, is read directly (several times faster
  // than through assimp); everything else goes through assimp.
  std::string ext = std::filesystem::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  if (ext == ".stl") {
    const FileBytes data = ReadWholeFile(path);
    TriangleMesh mesh;
    try {
      if (ParseBinaryStl(data, &mesh)) return mesh;
    } catch (const InputError&) {
      Fail(path, "mesh has a non-finite vertex coordinate");
    }
  }

  Assimp::Importer importer;
  // Only what is needed: triangles. No vertex joining (done exactly below), no normals.
  importer.SetPropertyInteger(AI_CONFIG_PP_SBP_REMOVE, aiPrimitiveType_POINT | aiPrimitiveType_LINE);
  const aiScene* scene = importer.ReadFile(path, aiProcess_Triangulate | aiProcess_SortByPType);
  if (!scene || !scene->mRootNode) {
    std::string why = importer.GetErrorString();
    std::replace(why.begin(), why.end(), '\n', ' ');
    Fail(path, "cannot read mesh (" + why + ")");
  }

  TriangleMesh mesh;
  size_t total_faces = 0;
  for (unsigned m = 0; m < scene->mNumMeshes; ++m) total_faces += scene->mMeshes[m]->mNumFaces;
  mesh.faces.reserve(total_faces);
  mesh.vertices.reserve(total_faces / 2 + 3);
  VertexMerger merger(&mesh.vertices, total_faces / 2 + 3);
  for (unsigned m = 0; m < scene->mNumMeshes; ++m) {
    const aiMesh* am = scene->mMeshes[m];
    std::vector<int> remap(am->mNumVertices);
    for (unsigned v = 0; v < am->mNumVertices; ++v) {
      const Eigen::Vector3f p(am->mVertices[v].x, am->mVertices[v].y, am->mVertices[v].z);
      if (!p.allFinite()) Fail(path, "mesh has a non-finite vertex coordinate");
      remap[v] = merger.Add(p[0], p[1], p[2]);
    }
    for (unsigned f = 0; f < am->mNumFaces; ++f) {
      const aiFace& face = am->mFaces[f];
      if (face.mNumIndices != 3) continue;  // points and lines carry no surface
      mesh.faces.emplace_back(remap[face.mIndices[0]], remap[face.mIndices[1]], remap[face.mIndices[2]]);
    }
  }
  if (mesh.faces.empty()) Fail(path, "mesh file holds no triangles");
  return mesh;
}

Vec3 MeshMassProperties::PrincipalInertia(double mass_kg) const {
  const Vec3& b = box_half_sizes;
  return Vec3(mass_kg * (b[1] * b[1] + b[2] * b[2]) / 3, mass_kg * (b[0] * b[0] + b[2] * b[2]) / 3,
              mass_kg * (b[0] * b[0] + b[1] * b[1]) / 3);
}

MeshMassProperties CompileMesh(TriangleMesh& mesh, const Vec3& refpos, const Quat& refquat,
                               const Vec3& scale, MeshInertiaMethod method,
                               double density_for_checks, const std::string& where) {
  const bool exact = method == MeshInertiaMethod::kExact;
  if (mesh.vertices.size() < 4) Fail(where, "a mesh needs at least 4 vertices");
  for (const Eigen::Vector3i& f : mesh.faces)
    for (int j = 0; j < 3; ++j)
      if (f[j] < 0 || f[j] >= static_cast<int>(mesh.vertices.size()))
        Fail(where, "mesh face refers to a missing vertex");

  // Reference frame, then scale (MuJoCo's order). Vertices stay float, as in MuJoCo.
  if (refpos != Vec3::Zero()) {
    const Eigen::Vector3f rp = refpos.cast<float>();
    for (Eigen::Vector3f& v : mesh.vertices) v -= rp;
  }
  if (refquat.w() != 1 || refquat.x() != 0 || refquat.y() != 0 || refquat.z() != 0) {
    const Mat3 r = refquat.normalized().toRotationMatrix();
    for (Eigen::Vector3f& v : mesh.vertices) v = (r.transpose() * v.cast<double>()).cast<float>();
  }
  if (scale != Vec3::Ones()) {
    for (Eigen::Vector3f& v : mesh.vertices)
      for (int i = 0; i < 3; ++i) v[i] = static_cast<float>(v[i] * scale[i]);
  }
  if (scale.prod() < 0)  // a mirroring scale turns the surface inside out: restore the winding
    for (Eigen::Vector3i& f : mesh.faces) std::swap(f[1], f[2]);

  auto vertex = [&](int i) { return mesh.vertices[i].data(); };
  double normal[3], center[3];

  // Area-weighted centroid of the faces: the apex of the volume pyramids.
  // (Face areas are recomputed in each pass: cheaper than storing them for large meshes.)
  double face_center[3] = {0, 0, 0};
  double area = 0;
  for (const Eigen::Vector3i& f : mesh.faces) {
    const double a = AreaNormalCenter(vertex(f[0]), vertex(f[1]), vertex(f[2]), normal, center);
    for (int j = 0; j < 3; ++j) face_center[j] += a * center[j];
    area += a;
  }
  if (area < kMinVal) Fail(where, "mesh surface area is too small");
  for (double& c : face_center) c /= area;

  // Volume and centroid from pyramids (apex: face centroid).
  double volume = 0;
  double centroid[3] = {0, 0, 0};
  for (const Eigen::Vector3i& f : mesh.faces) {
    const double a = AreaNormalCenter(vertex(f[0]), vertex(f[1]), vertex(f[2]), normal, center);
    const double to_face[3] = {center[0] - face_center[0], center[1] - face_center[1], center[2] - face_center[2]};
    double vol = Dot3(to_face, normal) * a / 3;
    if (!exact) vol = std::abs(vol);
    volume += vol;
    for (int j = 0; j < 3; ++j) centroid[j] += vol * (center[j] * 3.0 / 4.0 + face_center[j] / 4.0);
  }
  if (volume < kMinVal) Fail(where, "mesh volume is too small");
  for (double& c : centroid) c /= volume;

  // Re-centre (in float, as MuJoCo stores it), then second moments from pyramids at the centroid.
  for (Eigen::Vector3f& v : mesh.vertices)
    for (int j = 0; j < 3; ++j) v[j] = static_cast<float>(v[j] - centroid[j]);
  static constexpr int kPairs[6][2] = {{0, 0}, {1, 1}, {2, 2}, {0, 1}, {0, 2}, {1, 2}};
  double moments[6] = {0, 0, 0, 0, 0, 0};
  volume = 0;
  for (const Eigen::Vector3i& f : mesh.faces) {
    const float* D = vertex(f[0]);
    const float* E = vertex(f[1]);
    const float* F = vertex(f[2]);
    const double a = AreaNormalCenter(D, E, F, normal, center);
    double vol = Dot3(center, normal) * a / 3;
    if (!exact) vol = std::abs(vol);
    volume += vol;
    for (int j = 0; j < 6; ++j)
      moments[j] += density_for_checks * vol / 20 * TetraMoment(D, E, F, kPairs[j][0], kPairs[j][1]);
  }
  Mat3 inertia;
  inertia << moments[1] + moments[2], -moments[3], -moments[4],  //
      -moments[3], moments[0] + moments[2], -moments[5],         //
      -moments[4], -moments[5], moments[0] + moments[1];

  // Principal axes, moments in decreasing order (MuJoCo's order), right-handed frame.
  Eigen::SelfAdjointEigenSolver<Mat3> eig(inertia);
  if (eig.info() != Eigen::Success || !inertia.allFinite()) Fail(where, "mesh inertia cannot be diagonalised");
  Vec3 principal(eig.eigenvalues()[2], eig.eigenvalues()[1], eig.eigenvalues()[0]);
  Mat3 axes;
  axes << eig.eigenvectors().col(2), eig.eigenvectors().col(1), eig.eigenvectors().col(0);
  if (axes.determinant() < 0) axes.col(2) = -axes.col(2);
  if (!(principal[2] >= kEps)) Fail(where, "mesh inertia has an eigenvalue that is too small");
  if (principal[0] + principal[1] < principal[2] || principal[0] + principal[2] < principal[1] ||
      principal[1] + principal[2] < principal[0])
    Fail(where, "mesh inertia violates the A + B >= C condition");

  MeshMassProperties out;
  out.frame_pos = Vec3(centroid[0], centroid[1], centroid[2]);
  out.frame_quat = Quat(axes).normalized();
  out.mesh_volume = volume;
  const double mass = volume * density_for_checks;
  out.box_half_sizes = Vec3(std::sqrt(6 * (principal[1] + principal[2] - principal[0]) / mass) / 2,
                            std::sqrt(6 * (principal[0] + principal[2] - principal[1]) / mass) / 2,
                            std::sqrt(6 * (principal[0] + principal[1] - principal[2]) / mass) / 2);
  out.geom_volume = exact ? volume : 8 * out.box_half_sizes.prod();

  // Express the vertices in the principal frame (float, as MuJoCo stores them).
  const Mat3 to_principal = out.frame_quat.toRotationMatrix().transpose();
  for (Eigen::Vector3f& v : mesh.vertices) {
    v = (to_principal * v.cast<double>()).cast<float>();
    out.aabb_half_sizes = out.aabb_half_sizes.cwiseMax(v.cast<double>().cwiseAbs());
  }
  return out;
}

}  // namespace rfb::sim
