// Triangle-mesh bodies: a closed mesh read from a Wavefront OBJ file and its signed distance.
//
// The OBJ reader takes `v` and `f` lines (polygons fan-triangulated from their first vertex, so a non-convex
// polygon must list first a vertex that sees all the others; indices 1-based, negative ones relative
// to the vertices read so far; the `v/vt/vn`, `v//vn` and `v/vt` forms, of which only the vertex is used)
// and ignores every other line. Vertices at exactly the same position are welded, so an exporter's split
// vertices (at texture seams) do not open the mesh.
//
// The mesh must be closed: every edge shared by exactly two triangles, which wind it in opposite directions
// (consistently oriented). A mesh wound inside out (negative volume) is turned outward.
//
// The signed distance (positive outside, as sim/bodies/shapes.h wants it) is the exact distance to the
// nearest triangle (an AABB tree over the triangles), its sign from the angle-weighted pseudonormal of the
// nearest feature (face, edge or vertex; Baerentzen & Aanaes 2005, correct for any point of a closed
// manifold mesh). It is computed once at the points of a uniform lattice in the body's frame, spacing
// 1/kMeshCells of the mesh's largest extent and kMeshMargin cells beyond its box on every side, and sampled
// trilinearly. Outside the lattice's box the distance is that to the box plus the value at the nearest
// boundary point (continuous, with an outward gradient; it may over-estimate the exact distance there, by
// at most the distance to the box).
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <glm/vec3.hpp>

#include "engine/uniform_grid.h"

namespace eddy {

inline constexpr int kMeshCells = 64;  // lattice cells along the mesh's largest extent
inline constexpr int kMeshMargin = 4;  // lattice cells beyond the mesh's box on each side
inline constexpr std::size_t kMaxObjBytes = std::size_t(64) << 20;  // largest OBJ file read

struct ObjMesh {
  std::vector<glm::vec3> vertices;
  std::vector<std::array<int, 3>> triangles;  // 0-based vertex indices
};

// Reads the OBJ file at `path`. Errors are InputErrors "sceneFile: field: path: ..." (a missing or unreadable
// file, one over kMaxObjBytes, a malformed number, an index of 0 or out of range, no triangles).
ObjMesh readObj(const std::string& path, const std::string& sceneFile, const std::string& field);
// The same for OBJ text already in memory (`path` only names it in errors).
ObjMesh parseObj(const std::string& text, const std::string& path, const std::string& sceneFile,
                 const std::string& field);

// Where a scene's mesh file `name` is: relative to the directory of `sceneFile` first, then to the current
// directory (an absolute name as it is). Throws InputError naming every path tried when none exists.
std::string resolveMeshPath(const std::string& name, const std::string& sceneFile, const std::string& field);

// The signed distance of a closed mesh (see the file comment). Immutable once built, so bodies share it.
class MeshSdf {
 public:
  // Checks that `mesh` is closed and consistently oriented (else InputError naming sceneFile, field and
  // `path`), turns it outward, and builds the lattice. Cost: one nearest-triangle query per lattice point
  // (about (kMeshCells + 2 kMeshMargin)^3 / 2 for a compact shape), in parallel.
  MeshSdf(ObjMesh mesh, const std::string& path, const std::string& sceneFile, const std::string& field);
  ~MeshSdf();
  MeshSdf(const MeshSdf&) = delete;
  MeshSdf& operator=(const MeshSdf&) = delete;

  // Signed distance at body-frame point p (m), from the lattice.
  float distance(const glm::vec3& p) const;
  // The exact signed distance at p (nearest triangle and pseudonormal), what the lattice holds at its points.
  float exactDistance(const glm::vec3& p) const;
  // Half extents of a box about the body's origin that holds the mesh (m).
  glm::vec3 bounds() const;
  glm::vec3 lower() const { return lower_; }  // the mesh's own box
  glm::vec3 upper() const { return upper_; }
  // Volume (m^3), exact for the triangles (divergence theorem).
  double volume() const { return volume_; }
  const ObjMesh& mesh() const { return mesh_; }
  const UniformGrid<float>& grid() const { return grid_; }
  // A number no other MeshSdf of this process has (for caches that key on the grid's address).
  std::uint64_t id() const { return id_; }
  const std::string& path() const { return path_; }

 private:
  struct Tree;
  ObjMesh mesh_;
  std::string path_;
  glm::vec3 lower_{0.0f}, upper_{0.0f};
  double volume_ = 0.0;
  std::unique_ptr<Tree> tree_;
  UniformGrid<float> grid_;
  std::uint64_t id_ = 0;
};

// Reads, checks and builds a mesh body's distance from the OBJ file at `path` (as resolveMeshPath found it),
// its vertices multiplied by `scale`.
std::shared_ptr<const MeshSdf> loadMeshSdf(const std::string& path, float scale, const std::string& sceneFile,
                                           const std::string& field);

}  // namespace eddy
