// Geometry of FrameView::bodies the renderer needs besides the shader's distances: a bounding sphere per
// body.
#pragma once

#include <cmath>

#include <glm/common.hpp>
#include <glm/geometric.hpp>

#include "engine/frame_view.h"

namespace eddy {

// Radius of a sphere about the body's position that holds the whole solid (0 for a plane, which has none).
inline float bodyBoundingRadius(const BodyView& b) {
  const glm::vec3 e = glm::abs(b.size);
  const float t = std::abs(b.thickness);
  switch (b.shape) {
    case BodyShape::Sphere:
      return e.x;
    case BodyShape::Box:
      return glm::length(e);
    case BodyShape::Capsule:
      return e.x + e.y;
    case BodyShape::Cylinder:
      return std::hypot(e.x, e.y);
    // The outer box is centred t/2 below the origin.
    case BodyShape::OpenBox:
      return 0.5f * t + glm::length(glm::vec3(e.x + t, e.y + 0.5f * t, e.z + t));
    case BodyShape::Bowl:
      return e.x + t;
    case BodyShape::Tank:
      return glm::length(e + t);
    // size: the half extents of a box about the origin that holds the mesh.
    case BodyShape::Mesh:
      return glm::length(e);
    case BodyShape::Plane:
      break;
  }
  return 0.0f;
}

}  // namespace eddy
