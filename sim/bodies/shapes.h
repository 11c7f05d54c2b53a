// The solid shapes a body can have, as signed distance functions in the body's own frame (positive in the
// fluid, negative in the solid, |grad| = 1 near the surface), and a quasi-uniform sampling of their surface.
// The containers (open box, bowl, tank) are shells whose fluid side includes their inside. A mesh is a closed
// triangle mesh whose distance is sampled from a lattice (sim/bodies/mesh.h). The renderer evaluates the same
// functions in its shader (assets/shaders/raymarch.frag; a mesh's lattice as a 3D texture);
// engine/frame_view.h documents what `size` and `thickness` mean for each shape.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include <glm/ext/matrix_double3x3.hpp>
#include <glm/ext/vector_double3.hpp>
#include <glm/geometric.hpp>
#include <glm/vec3.hpp>

#include "engine/frame_view.h"

namespace eddy {

class MeshSdf;

struct ShapeGeometry {
  BodyShape shape = BodyShape::Sphere;
  glm::vec3 size{0.1f};    // m; see BodyView
  float thickness = 0.0f;  // m; the containers' walls
  // Mesh: the mesh and its distance lattice, already scaled (shared: copies of a body stay cheap); `size`
  // then holds its bounds().
  std::shared_ptr<const MeshSdf> mesh{};
  // Signed distance from the surface at body-frame point p (m), positive outside the solid.
  float distance(const glm::vec3& p) const;
  // The outward unit normal (the normalized gradient of `distance`, by central differences of step h).
  glm::vec3 normal(const glm::vec3& p, float h) const;
  // The support point: a point x of the solid with the largest d . x, for a body-frame direction d (m): exact
  // for the sphere, box, capsule and cylinder (a face's or an edge's centre where d ties, e.g. a box's bottom
  // face for d = -y) and a mesh's vertices; for the containers, a corner of their bounding box.
  glm::vec3 supportPoint(const glm::vec3& d) const;
  // The support function d . supportPoint(d) (m).
  float support(const glm::vec3& d) const { return glm::dot(d, supportPoint(d)); }
  // Mass properties at unit density (exact for every solid shape; a mesh's for its triangles): the volume
  // (m^3), the centroid in the body frame (m; the origin but for a mesh) and the inertia tensor about the
  // centroid (m^5: times the density, kg m^2). The containers are never dynamic and report their bounding
  // box's.
  struct MassProperties {
    double volume = 0.0;
    glm::dvec3 centroid{0.0};
    glm::dmat3 inertia{0.0};
  };
  MassProperties massProperties() const;
  // Half extents of a box holding the solid, centred on the body's origin (m).
  glm::vec3 bounds() const;
  // Volume of the solid (m^3), exact for every shape (a mesh's for its triangles).
  double volume() const;
};

const char* shapeName(BodyShape s);
// The shape names as scenes write them, BodyShape order: plane, sphere, box, capsule, cylinder, open_box,
// bowl, tank, mesh.
const std::vector<std::string>& shapeNames();

struct SurfaceSample {
  glm::vec3 position{0.0f};  // on the surface, body frame
  glm::vec3 normal{0.0f};    // outward (into the fluid)
  float area = 0.0f;         // the patch it stands for (m^2)
};

// Points on the surface about `spacing` apart: the centres of a lattice of that spacing (offset so that no
// centre lies on an axis-aligned face's plane) that lie within spacing/2 of the surface, projected onto it.
// A slab of thickness `spacing` about a surface holds area/spacing^2 lattice centres whatever its
// orientation, so each sample stands for spacing^2 of area; the areas are then scaled so that they sum to
// the surface's area as measured by the same slab count on a lattice four times finer.
std::vector<SurfaceSample> sampleSurface(const ShapeGeometry& g, float spacing);

}  // namespace eddy
