#include "render/overlays.h"

#include <glad/gl.h>

#include <algorithm>
#include <cmath>

#include <glm/geometric.hpp>
#include <glm/gtc/type_ptr.hpp>
#include <glm/mat4x4.hpp>

#include "render/bodies.h"
#include "render/camera_math.h"
#include "render/colormap.h"
#include "render/gl_program.h"
#include "render/shaders/colormap_glsl.h"
#include "render/shaders/overlay_frag.h"
#include "render/shaders/overlay_vert.h"
#include "render/shaders/slice_frag.h"
#include "render/shaders/slice_vert.h"

namespace eddy {
namespace {

glm::vec3 gridMin(const GridGeometry& g) {
  return g.origin;
}
glm::vec3 gridMax(const GridGeometry& g) {
  return g.extentMax();
}

bool usable(const auto* grid) {
  return grid && !grid->empty() && grid->size() == grid->shape().count() && grid->spacing() > 0.0f;
}

// A line arrow from p to tip (3 GL_LINES pairs: shaft and two barbs), its head's barbs in the plane of the
// arrow and `normal` (any other plane when they are parallel).
void appendArrow(std::vector<glm::vec3>& out, glm::vec3 p, glm::vec3 tip, glm::vec3 normal) {
  const glm::vec3 u = tip - p;
  const float length = glm::length(u);
  glm::vec3 side = glm::cross(u, normal);
  if (glm::dot(side, side) < 1e-12f * length * length)
    side = glm::cross(u, glm::vec3(normal.x == 0.0f, normal.x != 0.0f, 0.0f));
  if (glm::dot(side, side) < 1e-12f * length * length) side = glm::cross(u, glm::vec3(0.0f, 0.0f, 1.0f));
  side = glm::normalize(side) * (0.25f * length);
  const glm::vec3 back = tip - 0.3f * u;
  for (const glm::vec3& q : {p, tip, tip, back + side, tip, back - side}) out.push_back(q);
}

void setMatrix(GLuint program, const char* name, const glm::mat4& m) {
  glUniformMatrix4fv(glGetUniformLocation(program, name), 1, GL_FALSE, glm::value_ptr(m));
}

}  // namespace

float Overlays::slicePlane(const GridGeometry& g, int axis, float position) {
  axis = std::clamp(axis, 0, 2);
  return glm::mix(gridMin(g)[axis], gridMax(g)[axis], std::clamp(position, 0.0f, 1.0f));
}

Overlays::Overlays() {
  pointProgram_ = buildProgram(shaders::k_overlay_vert, shaders::k_overlay_frag, "overlay");
  try {
    sliceProgram_ = buildProgram(shaders::k_slice_vert,
                                 afterVersionLine(shaders::k_slice_frag, shaders::k_colormap_glsl), "slice");
  } catch (...) {
    glDeleteProgram(pointProgram_);
    throw;
  }
  for (Buffer* b : {&vortons_, &tracers_, &lines_}) {
    glGenVertexArrays(1, &b->array);
    glGenBuffers(1, &b->buffer);
    glBindVertexArray(b->array);
    glBindBuffer(GL_ARRAY_BUFFER, b->buffer);
    glEnableVertexAttribArray(0);
    glVertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, sizeof(Vertex), nullptr);
    glEnableVertexAttribArray(1);
    glVertexAttribPointer(1, 3, GL_FLOAT, GL_FALSE, sizeof(Vertex),
                          reinterpret_cast<const void*>(offsetof(Vertex, color)));
  }
  // Slice quad and colour bar: 4 + 4 vertices of (x, y, z, value), drawn as two triangle strips.
  glGenVertexArrays(1, &sliceArray_);
  glGenBuffers(1, &sliceBuffer_);
  glBindVertexArray(sliceArray_);
  glBindBuffer(GL_ARRAY_BUFFER, sliceBuffer_);
  glBufferData(GL_ARRAY_BUFFER, 8 * 4 * sizeof(float), nullptr, GL_DYNAMIC_DRAW);
  glEnableVertexAttribArray(0);
  glVertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, 4 * sizeof(float), nullptr);
  glEnableVertexAttribArray(1);
  glVertexAttribPointer(1, 1, GL_FLOAT, GL_FALSE, 4 * sizeof(float),
                        reinterpret_cast<const void*>(3 * sizeof(float)));
  glBindVertexArray(0);
  glGenTextures(1, &sliceTexture_);
  glBindTexture(GL_TEXTURE_3D, sliceTexture_);
  // Linear: the trilinear basis of UniformGrid::sample, so a test can predict a slice pixel on the CPU.
  glTexParameteri(GL_TEXTURE_3D, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
  glTexParameteri(GL_TEXTURE_3D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
  for (const GLenum wrap : {GL_TEXTURE_WRAP_S, GL_TEXTURE_WRAP_T, GL_TEXTURE_WRAP_R})
    glTexParameteri(GL_TEXTURE_3D, wrap, GL_CLAMP_TO_EDGE);
  glTexParameteri(GL_TEXTURE_3D, GL_TEXTURE_BASE_LEVEL, 0);
  glTexParameteri(GL_TEXTURE_3D, GL_TEXTURE_MAX_LEVEL, 0);
  const float zero = 0.0f;
  glTexImage3D(GL_TEXTURE_3D, 0, GL_R32F, 1, 1, 1, 0, GL_RED, GL_FLOAT, &zero);
  sliceShape_ = GridShape{1, 1, 1};
}

Overlays::~Overlays() {
  for (Buffer* b : {&vortons_, &tracers_, &lines_}) {
    if (b->buffer) glDeleteBuffers(1, &b->buffer);
    if (b->array) glDeleteVertexArrays(1, &b->array);
  }
  if (sliceBuffer_) glDeleteBuffers(1, &sliceBuffer_);
  if (sliceArray_) glDeleteVertexArrays(1, &sliceArray_);
  if (sliceTexture_) glDeleteTextures(1, &sliceTexture_);
  if (pointProgram_) glDeleteProgram(pointProgram_);
  if (sliceProgram_) glDeleteProgram(sliceProgram_);
}

void Overlays::fill(Buffer& b, const std::vector<Vertex>& vertices) {
  b.count = int(vertices.size());
  if (vertices.empty()) return;
  glBindBuffer(GL_ARRAY_BUFFER, b.buffer);
  glBufferData(GL_ARRAY_BUFFER, GLsizeiptr(vertices.size() * sizeof(Vertex)), vertices.data(),
               GL_STREAM_DRAW);
}

void Overlays::upload(const FrameView& frame, const RenderSettings& s) {
  info_ = OverlayInfo{};
  vortons_.count = tracers_.count = lines_.count = 0;
  hasSlice_ = false;

  if (s.showVortons && !frame.vortonPositions.empty()) {
    const std::size_t n = frame.vortonPositions.size();
    const bool hasOmega = frame.vortonVorticity.size() == n;
    float top = s.vortonOmegaMax;
    if (!(top > 0.0f) && hasOmega)
      for (const float w : frame.vortonVorticity) top = std::max(top, w);
    top = top > 0.0f ? top : 1.0f;
    info_.vortonOmegaMax = top;
    staging_.resize(n);
    for (std::size_t i = 0; i < n; ++i)
      staging_[i] = {frame.vortonPositions[i],
                     colormap(ColorMap::Viridis, hasOmega ? frame.vortonVorticity[i] / top : 1.0f)};
    fill(vortons_, staging_);
  }
  if (s.showTracers && !frame.tracerPositions.empty()) {
    staging_.resize(frame.tracerPositions.size());
    for (std::size_t i = 0; i < staging_.size(); ++i) staging_[i] = {frame.tracerPositions[i], s.tracerColor};
    fill(tracers_, staging_);
  }

  staging_.clear();
  const int axis = std::clamp(s.sliceAxis, 0, 2);
  if (s.showBounds) {
    const UniformGrid<float>* grid = usable(frame.sdf)       ? frame.sdf
                                     : usable(frame.density) ? frame.density
                                                             : nullptr;
    if (grid) {
      const glm::vec3 lo = gridMin(grid->geometry()), hi = gridMax(grid->geometry());
      auto corner = [&](int c) {
        return glm::vec3((c & 1) ? hi.x : lo.x, (c & 2) ? hi.y : lo.y, (c & 4) ? hi.z : lo.z);
      };
      for (int c = 0; c < 8; ++c)
        for (const int bit : {1, 2, 4})  // each edge once: from the corner with the bit clear
          if (!(c & bit)) {
            staging_.push_back({corner(c), s.boundsColor});
            staging_.push_back({corner(c | bit), s.boundsColor});
          }
    }
  }
  // Velocity arrows, coloured by speed over the largest speed drawn: from the lattice and from the bodies.
  std::vector<glm::vec3> arrows;  // 6 points per arrow
  std::vector<float> speeds;      // per arrow; < 0: a body's angular velocity (fixed colour)
  float top = 0.0f;
  if (s.showVelocity && usable(frame.velocity)) {
    // Arrows from lattice points on the plane nearest the slice position, every `stride` points. The head's
    // barbs lie in the plane of the arrow and the slice normal.
    const UniformGrid<glm::vec3>& v = *frame.velocity;
    const GridGeometry& g = v.geometry();
    const int stride = std::clamp(s.velocityStride, 1, 64);
    const int n[3] = {g.shape.nx, g.shape.ny, g.shape.nz};
    const int a1 = (axis + 1) % 3, a2 = (axis + 2) % 3;
    const int plane = std::clamp(
        int(std::lround(std::clamp(s.slicePosition, 0.0f, 1.0f) * float(n[axis] - 1))), 0, n[axis] - 1);
    const glm::vec3 normal(axis == 0, axis == 1, axis == 2);
    for (int b = 0; b < n[a2]; b += stride)
      for (int a = 0; a < n[a1]; a += stride) {
        int ijk[3];
        ijk[axis] = plane, ijk[a1] = a, ijk[a2] = b;
        const glm::vec3 p = g.position(ijk[0], ijk[1], ijk[2]);
        const glm::vec3 u = v.at(ijk[0], ijk[1], ijk[2]);
        const float speed = glm::length(u);
        if (!(speed > 0.0f) || !std::isfinite(speed)) continue;
        top = std::max(top, speed);
        appendArrow(arrows, p, p + u * std::max(s.velocityScale, 0.0f), normal);
        speeds.push_back(speed);
      }
    if (s.slice == SliceField::Off) info_.slicePlane = slicePlane(g, axis, s.slicePosition);
  }
  if (s.showVelocity && s.showBodyVelocity) {
    // Each body's velocity from its position, and its angular velocity along the spin axis, as long as the
    // speed of a point at the body's bounding radius (|omega| r) would draw.
    const float scale = std::max(s.velocityScale, 0.0f);
    for (const BodyView& b : frame.bodies) {
      if (b.shape == BodyShape::Plane) continue;
      const float speed = glm::length(b.velocity), spin = glm::length(b.angularVelocity);
      if (speed > 0.0f && std::isfinite(speed) && std::isfinite(glm::length(b.position))) {
        top = std::max(top, speed);
        appendArrow(arrows, b.position, b.position + b.velocity * scale, glm::vec3(0.0f, 1.0f, 0.0f));
        speeds.push_back(speed);
      }
      const float rim = spin * bodyBoundingRadius(b);
      if (rim > 0.0f && std::isfinite(rim) && std::isfinite(glm::length(b.position))) {
        appendArrow(arrows, b.position, b.position + b.angularVelocity / spin * (rim * scale),
                    glm::vec3(0.0f, 1.0f, 0.0f));
        speeds.push_back(-1.0f);
      }
    }
  }
  for (std::size_t i = 0; i < speeds.size(); ++i) {
    const glm::vec3 color =
        speeds[i] < 0.0f ? glm::vec3(1.0f, 0.25f, 0.85f) : colormap(ColorMap::Viridis, speeds[i] / top);
    for (int k = 0; k < 6; ++k) staging_.push_back({arrows[6 * i + std::size_t(k)], color});
  }
  info_.velocityMax = top;
  fill(lines_, staging_);

  const UniformGrid<float>* field = s.slice == SliceField::Density       ? frame.density
                                    : s.slice == SliceField::Sdf         ? frame.sdf
                                    : s.slice == SliceField::Temperature ? frame.temperature
                                    : s.slice == SliceField::Smoke       ? frame.smoke
                                    : s.slice == SliceField::Flame       ? frame.flame
                                                                         : nullptr;
  if (usable(field)) {
    sliceField_ = s.slice;
    sliceGeometry_ = field->geometry();
    float lo = s.sliceMin, hi = s.sliceMax;
    if (lo == 0.0f && hi == 0.0f) {
      // Automatic: density, temperature (K above ambient), smoke and flame over their [min, max]; distance
      // symmetric about 0 (white = the surface), up to the SDF's clamp when it has one.
      const auto [mn, mx] = std::minmax_element(field->values().begin(), field->values().end());
      if (s.slice == SliceField::Sdf) {
        hi = frame.sdfMaxDistance > 0.0f ? frame.sdfMaxDistance : std::max(std::abs(*mn), std::abs(*mx));
        lo = -hi;
      } else {
        lo = *mn, hi = *mx;
      }
    }
    if (!(hi > lo)) hi = lo + 1.0f;  // a constant field shows the map's bottom colour, not NaN
    info_.slice = true;
    info_.sliceMin = lo, info_.sliceMax = hi;
    info_.slicePlane = slicePlane(sliceGeometry_, axis, s.slicePosition);
    uploadR32F3D(sliceTexture_, sliceGeometry_.shape, field->data(), sliceShape_);
    hasSlice_ = true;
  }
}

void Overlays::draw(const Camera& camera, const RenderSettings& s, int width, int height) {
  const bool points = vortons_.count > 0 || tracers_.count > 0 || lines_.count > 0;
  if (!points && !hasSlice_) return;
  glViewport(0, 0, width, height);
  glDisable(GL_DEPTH_TEST);
  glDisable(GL_BLEND);
  glDisable(GL_SCISSOR_TEST);
  const glm::mat4 viewProj = viewProjection(camera, float(width) / float(std::max(height, 1)));

  if (hasSlice_ && s.slice == sliceField_) {
    const int axis = std::clamp(s.sliceAxis, 0, 2), a1 = (axis + 1) % 3, a2 = (axis + 2) % 3;
    const glm::vec3 lo = gridMin(sliceGeometry_), hi = gridMax(sliceGeometry_);
    const float plane = slicePlane(sliceGeometry_, axis, s.slicePosition);
    float quad[8][4] = {};
    for (int c = 0; c < 4; ++c) {  // strip order: (lo, lo), (hi, lo), (lo, hi), (hi, hi)
      quad[c][axis] = plane;
      quad[c][a1] = (c & 1) ? hi[a1] : lo[a1];
      quad[c][a2] = (c & 2) ? hi[a2] : lo[a2];
    }
    // Colour bar at the right edge in clip space: 16 px wide, 70% of the height, t from 0 (bottom) to 1.
    const float x0 = 1.0f - 2.0f * 30.0f / float(width), x1 = 1.0f - 2.0f * 14.0f / float(width);
    for (int c = 0; c < 4; ++c) {
      quad[4 + c][0] = (c & 1) ? x1 : x0;
      quad[4 + c][1] = (c & 2) ? 0.7f : -0.7f;
      quad[4 + c][3] = (c & 2) ? 1.0f : 0.0f;
    }
    glBindVertexArray(sliceArray_);
    glBindBuffer(GL_ARRAY_BUFFER, sliceBuffer_);
    glBufferSubData(GL_ARRAY_BUFFER, 0, sizeof(quad), quad);
    glUseProgram(sliceProgram_);
    glActiveTexture(GL_TEXTURE0);
    glBindTexture(GL_TEXTURE_3D, sliceTexture_);
    const glm::vec3 n(float(sliceGeometry_.shape.nx), float(sliceGeometry_.shape.ny),
                      float(sliceGeometry_.shape.nz));
    const float h = sliceGeometry_.spacing;
    const glm::vec3 scale = 1.0f / (h * n), offset = (0.5f - sliceGeometry_.origin / h) / n;
    glUniform1i(glGetUniformLocation(sliceProgram_, "uField"), 0);
    glUniform3f(glGetUniformLocation(sliceProgram_, "uTexScale"), scale.x, scale.y, scale.z);
    glUniform3f(glGetUniformLocation(sliceProgram_, "uTexOffset"), offset.x, offset.y, offset.z);
    glUniform2f(glGetUniformLocation(sliceProgram_, "uRange"), info_.sliceMin, info_.sliceMax);
    glUniform1i(glGetUniformLocation(sliceProgram_, "uMap"),
                int(sliceField_ == SliceField::Sdf ? ColorMap::Diverging : ColorMap::Viridis));
    glUniform1i(glGetUniformLocation(sliceProgram_, "uMode"), 0);
    setMatrix(sliceProgram_, "uViewProj", viewProj);
    glDrawArrays(GL_TRIANGLE_STRIP, 0, 4);
    if (s.showColorBar) {
      glUniform1i(glGetUniformLocation(sliceProgram_, "uMode"), 1);
      setMatrix(sliceProgram_, "uViewProj", glm::mat4(1.0f));
      glDrawArrays(GL_TRIANGLE_STRIP, 4, 4);
    }
  }

  if (points) {
    glUseProgram(pointProgram_);
    setMatrix(pointProgram_, "uViewProj", viewProj);
    glEnable(GL_PROGRAM_POINT_SIZE);
    const GLint size = glGetUniformLocation(pointProgram_, "uPointSize");
    const GLint round = glGetUniformLocation(pointProgram_, "uRound");
    if (lines_.count > 0) {
      glUniform1f(size, 1.0f);
      glUniform1i(round, 0);
      glBindVertexArray(lines_.array);
      glDrawArrays(GL_LINES, 0, lines_.count);
    }
    glUniform1i(round, 1);
    if (tracers_.count > 0) {
      glUniform1f(size, std::clamp(s.tracerPointSize, 1.0f, 64.0f));
      glBindVertexArray(tracers_.array);
      glDrawArrays(GL_POINTS, 0, tracers_.count);
    }
    if (vortons_.count > 0) {
      glUniform1f(size, std::clamp(s.vortonPointSize, 1.0f, 64.0f));
      glBindVertexArray(vortons_.array);
      glDrawArrays(GL_POINTS, 0, vortons_.count);
    }
    glDisable(GL_PROGRAM_POINT_SIZE);
  }
  glBindVertexArray(0);
}

}  // namespace eddy
