#include "render/raymarcher.h"

#include <glad/gl.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include <glm/common.hpp>
#include <glm/exponential.hpp>
#include <glm/geometric.hpp>
#include <glm/vec3.hpp>

#include "render/shaders/fullscreen_vert.h"
#include "render/shaders/raymarch_frag.h"

namespace eddy {

// A linked variant and its uniform locations, looked up once (names match assets/shaders/raymarch.frag; a
// uniform a variant compiled out is -1, which glUniform ignores).
struct Raymarcher::Program {
  GLuint id = 0;
  GLint resolution, eye, forward, right, up, pixelAngle;
  GLint sdf, hasSurface, gridMin, gridMax, texScale, texOffset, texel, spacing, hitEpsilon;
  GLint liquidColor, sigma, ior, diffuse, shininess;
  GLint groundHeight, checkerSize, groundA, groundB, sunDir, sunColor, skyZenith, skyHorizon;
  GLint exposure, maxSteps, maxInsideSteps, shadowSteps;
  ~Program() {
    if (id) glDeleteProgram(id);
  }
};

namespace {

GLuint compile(GLenum stage, const char* source, const char* name) {
  const GLuint shader = glCreateShader(stage);
  glShaderSource(shader, 1, &source, nullptr);
  glCompileShader(shader);
  GLint ok = GL_FALSE;
  glGetShaderiv(shader, GL_COMPILE_STATUS, &ok);
  if (ok != GL_TRUE) {
    GLint length = 0;
    glGetShaderiv(shader, GL_INFO_LOG_LENGTH, &length);
    std::string log(std::size_t(std::max(length, 1)), '\0');
    glGetShaderInfoLog(shader, length, nullptr, log.data());
    glDeleteShader(shader);
    throw std::runtime_error(std::string("raymarcher: shader ") + name + " failed to compile:\n" + log);
  }
  return shader;
}

GLuint link(GLuint vertex, GLuint fragment) {
  const GLuint program = glCreateProgram();
  glAttachShader(program, vertex);
  glAttachShader(program, fragment);
  glLinkProgram(program);
  glDetachShader(program, vertex);
  glDetachShader(program, fragment);
  glDeleteShader(vertex);
  glDeleteShader(fragment);
  GLint ok = GL_FALSE;
  glGetProgramiv(program, GL_LINK_STATUS, &ok);
  if (ok != GL_TRUE) {
    GLint length = 0;
    glGetProgramiv(program, GL_INFO_LOG_LENGTH, &length);
    std::string log(std::size_t(std::max(length, 1)), '\0');
    glGetProgramInfoLog(program, length, nullptr, log.data());
    glDeleteProgram(program);
    throw std::runtime_error("raymarcher: shader program failed to link:\n" + log);
  }
  return program;
}

void setVec3(GLint location, const glm::vec3& v) {
  glUniform3f(location, v.x, v.y, v.z);
}

// An orthonormal camera frame even for a degenerate up vector or eye == target.
void cameraBasis(const Camera& camera, glm::vec3& forward, glm::vec3& right, glm::vec3& up) {
  const glm::vec3 toTarget = camera.target - camera.eye;
  forward = glm::dot(toTarget, toTarget) > 1e-20f ? glm::normalize(toTarget) : glm::vec3(0.0f, 0.0f, -1.0f);
  glm::vec3 r = glm::cross(forward, camera.up);
  if (glm::dot(r, r) < 1e-12f)
    r = glm::cross(forward, std::abs(forward.y) < 0.9f ? glm::vec3(0, 1, 0) : glm::vec3(1, 0, 0));
  right = glm::normalize(r);
  up = glm::cross(right, forward);
}

}  // namespace

const Raymarcher::Program& Raymarcher::program(const RenderSettings& settings, int pass) {
  const int view = std::clamp(static_cast<int>(settings.view), 0, 3);
  // The switches only change the shaded view; debug views share one variant each.
  const bool shaded = view == 0, refraction = shaded && settings.refraction,
             shadow = shaded && settings.groundShadow;
  std::unique_ptr<Program>& slot =
      programs_[std::size_t(view * 12 + pass * 4 + (refraction ? 2 : 0) + (shadow ? 1 : 0))];
  if (slot) return *slot;

  // Defines go right after the #version line, which must stay first.
  const std::string source = shaders::k_raymarch_frag;
  const std::size_t afterVersion = source.find('\n') + 1;
  const std::string fragment = source.substr(0, afterVersion) + "#define EDDY_VIEW " + std::to_string(view) +
                               "\n#define EDDY_REFRACTION " + (refraction ? "1" : "0") +
                               "\n#define EDDY_GROUND_SHADOW " + (shadow ? "1" : "0") +
                               "\n#define EDDY_PASS " + std::to_string(pass) + "\n" +
                               source.substr(afterVersion);
  auto p = std::make_unique<Program>();
  p->id = link(compile(GL_VERTEX_SHADER, shaders::k_fullscreen_vert, "fullscreen.vert"),
               compile(GL_FRAGMENT_SHADER, fragment.c_str(), "raymarch.frag"));
  auto at = [&](const char* name) { return glGetUniformLocation(p->id, name); };
  p->resolution = at("uResolution"), p->eye = at("uEye"), p->forward = at("uForward"),
  p->right = at("uRight");
  p->up = at("uUp"), p->pixelAngle = at("uPixelAngle"), p->sdf = at("uSdf"),
  p->hasSurface = at("uHasSurface");
  p->gridMin = at("uGridMin"), p->gridMax = at("uGridMax"), p->texScale = at("uTexScale");
  p->texOffset = at("uTexOffset"), p->texel = at("uTexel"), p->spacing = at("uSpacing");
  p->hitEpsilon = at("uHitEpsilon"), p->liquidColor = at("uLiquidColor"), p->sigma = at("uSigma");
  p->ior = at("uIor"), p->diffuse = at("uDiffuse"), p->shininess = at("uShininess");
  p->groundHeight = at("uGroundHeight"), p->checkerSize = at("uCheckerSize"), p->groundA = at("uGroundA");
  p->groundB = at("uGroundB"), p->sunDir = at("uSunDir"), p->sunColor = at("uSunColor");
  p->skyZenith = at("uSkyZenith"), p->skyHorizon = at("uSkyHorizon"), p->exposure = at("uExposure");
  p->maxSteps = at("uMaxSteps"), p->maxInsideSteps = at("uMaxInsideSteps"),
  p->shadowSteps = at("uShadowSteps");
  slot = std::move(p);
  return *slot;
}

Raymarcher::Raymarcher() {
  // Compile the default now: shader errors surface at creation, not mid-run.
  program(RenderSettings{}, kBackgroundPass);
  program(RenderSettings{}, kLiquidPass);
  // Core profile draws need a bound vertex array even when the vertex shader reads no attributes.
  glGenVertexArrays(1, &vertexArray_);
  glGenTextures(1, &texture_);
  glBindTexture(GL_TEXTURE_3D, texture_);
  // Linear filtering is the same trilinear basis as UniformGrid::sample; clamping keeps the box faces exact.
  glTexParameteri(GL_TEXTURE_3D, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
  glTexParameteri(GL_TEXTURE_3D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
  glTexParameteri(GL_TEXTURE_3D, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
  glTexParameteri(GL_TEXTURE_3D, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
  glTexParameteri(GL_TEXTURE_3D, GL_TEXTURE_WRAP_R, GL_CLAMP_TO_EDGE);
  glTexParameteri(GL_TEXTURE_3D, GL_TEXTURE_BASE_LEVEL, 0);
  glTexParameteri(GL_TEXTURE_3D, GL_TEXTURE_MAX_LEVEL, 0);
  // A 1-texel placeholder so the sampler is always complete, even before the first surface arrives.
  const float far = 1.0f;
  glTexImage3D(GL_TEXTURE_3D, 0, GL_R32F, 1, 1, 1, 0, GL_RED, GL_FLOAT, &far);
  textureShape_ = GridShape{1, 1, 1};
}

Raymarcher::~Raymarcher() {
  if (texture_) glDeleteTextures(1, &texture_);
  if (vertexArray_) glDeleteVertexArrays(1, &vertexArray_);
  for (auto& p : programs_) p.reset();
}

namespace {

// Lattice box of the points closer to the surface than `threshold` (or inside), widened by one point so it
// covers every cell touching them; false when there is none. Outside it every cell's corners are >=
// threshold, so the trilinear field is too: no ray can hit there and the shader skips it.
bool activeBox(const UniformGrid<float>& grid, float threshold, glm::ivec3& lo, glm::ivec3& hi) {
  const int nx = grid.nx(), ny = grid.ny(), nz = grid.nz();
  lo = glm::ivec3(nx, ny, nz);
  hi = glm::ivec3(-1);
  for (int k = 0; k < nz; ++k)
    for (int j = 0; j < ny; ++j) {
      const float* row = &grid[grid.index(0, j, k)];
      int first = 0;
      while (first < nx && !(row[first] < threshold)) ++first;
      if (first == nx) continue;
      int last = nx - 1;
      while (!(row[last] < threshold)) --last;
      lo = glm::min(lo, glm::ivec3(first, j, k));
      hi = glm::max(hi, glm::ivec3(last, j, k));
    }
  if (hi.x < 0) return false;
  lo = glm::max(lo - 1, glm::ivec3(0));
  hi = glm::min(hi + 1, glm::ivec3(nx - 1, ny - 1, nz - 1));
  return true;
}

}  // namespace

void Raymarcher::uploadSdf(const FrameView& frame) {
  const UniformGrid<float>* grid = frame.sdf;
  hasSurface_ = frame.hasSurface && grid && !grid->empty() && grid->size() == grid->shape().count() &&
                grid->spacing() > 0.0f;
  if (!hasSurface_) return;
  geometry_ = grid->geometry();
  // Above the largest hit threshold (1 cell), so the box is conservative for every setting.
  glm::ivec3 lo, hi;
  hasSurface_ = activeBox(*grid, 2.0f * geometry_.spacing, lo, hi);
  if (!hasSurface_) return;
  activeMin_ = geometry_.position(lo.x, lo.y, lo.z);
  activeMax_ = geometry_.position(hi.x, hi.y, hi.z);
  const GridShape& s = geometry_.shape;
  glBindTexture(GL_TEXTURE_3D, texture_);
  glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
  // x fastest, then y, then z is exactly GL's width/height/depth order: no reshuffle.
  if (s == textureShape_) {
    glTexSubImage3D(GL_TEXTURE_3D, 0, 0, 0, 0, s.nx, s.ny, s.nz, GL_RED, GL_FLOAT, grid->data());
  } else {
    glTexImage3D(GL_TEXTURE_3D, 0, GL_R32F, s.nx, s.ny, s.nz, 0, GL_RED, GL_FLOAT, grid->data());
    textureShape_ = s;
  }
}

void Raymarcher::draw(const Camera& camera, const RenderSettings& settings, int width, int height) {
  glViewport(0, 0, width, height);
  glDisable(GL_DEPTH_TEST);
  glDisable(GL_BLEND);
  glBindVertexArray(vertexArray_);
  glActiveTexture(GL_TEXTURE0);
  glBindTexture(GL_TEXTURE_3D, texture_);
  if (settings.view != RenderView::Shaded) {
    drawPass(program(settings, kAllPass), camera, settings, width, height);
    return;
  }
  // llvmpipe pays for every instruction of a shader on every pixel, taken branch or not, but the scissor test
  // culls whole pixels before shading. So the full liquid shader runs only inside the screen rectangle of the
  // traced box, and everywhere else a background-only variant (liquid pixels discarded) draws first.
  drawPass(program(settings, kBackgroundPass), camera, settings, width, height);
  if (!hasSurface_) return;
  int x0 = 0, y0 = 0, x1 = width, y1 = height;
  if (!screenRectangle(camera, width, height, x0, y0, x1, y1)) return;  // box off screen
  glEnable(GL_SCISSOR_TEST);
  glScissor(x0, y0, x1 - x0, y1 - y0);
  drawPass(program(settings, kLiquidPass), camera, settings, width, height);
  glDisable(GL_SCISSOR_TEST);
}

bool Raymarcher::screenRectangle(const Camera& camera, int width, int height, int& x0, int& y0, int& x1,
                                 int& y1) const {
  glm::vec3 forward, right, up;
  cameraBasis(camera, forward, right, up);
  const float tanHalf = std::tan(0.5f * std::clamp(camera.fovYDegrees, 1.0f, 179.0f) * 3.14159265f / 180.0f);
  const float aspect = float(width) / float(std::max(height, 1));
  float lo[2] = {1e30f, 1e30f}, hi[2] = {-1e30f, -1e30f};
  for (int corner = 0; corner < 8; ++corner) {
    const glm::vec3 p((corner & 1) ? activeMax_.x : activeMin_.x, (corner & 2) ? activeMax_.y : activeMin_.y,
                      (corner & 4) ? activeMax_.z : activeMin_.z);
    const glm::vec3 rel = p - camera.eye;
    const float z = glm::dot(rel, forward);
    // A corner at or behind the eye projects nowhere useful: keep the whole frame.
    if (z < 1e-4f) return true;
    const float ndc[2] = {glm::dot(rel, right) / (z * tanHalf * aspect), glm::dot(rel, up) / (z * tanHalf)};
    for (int a = 0; a < 2; ++a) lo[a] = std::min(lo[a], ndc[a]), hi[a] = std::max(hi[a], ndc[a]);
  }
  // The box is convex and in front of the eye, so its image lies inside its corners' image; one pixel of
  // margin covers rounding.
  auto pixel = [](float ndc, int size) { return (ndc * 0.5f + 0.5f) * float(size); };
  x0 = std::max(0, int(std::floor(pixel(lo[0], width))) - 1);
  y0 = std::max(0, int(std::floor(pixel(lo[1], height))) - 1);
  x1 = std::min(width, int(std::ceil(pixel(hi[0], width))) + 1);
  y1 = std::min(height, int(std::ceil(pixel(hi[1], height))) + 1);
  return x0 < x1 && y0 < y1;
}

void Raymarcher::drawPass(const Program& u, const Camera& camera, const RenderSettings& settings, int width,
                          int height) {
  glUseProgram(u.id);
  glUniform1i(u.sdf, 0);

  glm::vec3 forward, right, up;
  cameraBasis(camera, forward, right, up);
  const float fov = std::clamp(camera.fovYDegrees, 1.0f, 179.0f) * 3.14159265f / 180.0f;
  const float tanHalf = std::tan(0.5f * fov);
  const float aspect = float(width) / float(std::max(height, 1));
  glUniform2f(u.resolution, float(width), float(height));
  setVec3(u.eye, camera.eye);
  setVec3(u.forward, forward);
  setVec3(u.right, right * (tanHalf * aspect));
  setVec3(u.up, up * tanHalf);
  glUniform1f(u.pixelAngle, 2.0f * tanHalf / float(std::max(height, 1)));

  glUniform1i(u.hasSurface, hasSurface_ ? 1 : 0);
  if (hasSurface_) {
    const GridShape& s = geometry_.shape;
    const glm::vec3 n(float(s.nx), float(s.ny), float(s.nz));
    const float h = geometry_.spacing;
    // tex = (lattice + 0.5) / n with lattice = (world - origin) / h: texel centres on lattice points.
    const glm::vec3 scale = 1.0f / (h * n);
    setVec3(u.gridMin, activeMin_);
    setVec3(u.gridMax, activeMax_);
    setVec3(u.texScale, scale);
    setVec3(u.texOffset, (0.5f - geometry_.origin / h) / n);
    setVec3(u.texel, 1.0f / n);
    glUniform1f(u.spacing, h);
    glUniform1f(u.hitEpsilon, std::clamp(settings.hitEpsilon, 1e-4f, 1.0f) * h);
  }

  const glm::vec3 liquid = glm::clamp(settings.liquidColor, glm::vec3(1e-3f), glm::vec3(1.0f));
  setVec3(u.liquidColor, liquid);
  // liquidColor^(absorption * L) == exp2(-sigma * L): the log is taken once here, not per pixel.
  setVec3(u.sigma, -std::max(settings.absorption, 0.0f) * glm::log2(liquid));
  glUniform1f(u.ior, std::max(settings.refractiveIndex, 1.0f));
  glUniform1f(u.diffuse, std::clamp(settings.diffuse, 0.0f, 1.0f));
  glUniform1f(u.shininess, std::max(settings.shininess, 1.0f));

  glUniform1f(u.groundHeight, settings.groundHeight);
  glUniform1f(u.checkerSize, std::max(settings.checkerSize, 1e-6f));
  setVec3(u.groundA, settings.groundColorA);
  setVec3(u.groundB, settings.groundColorB);
  const glm::vec3 sun = settings.sunDirection;
  setVec3(u.sunDir, glm::dot(sun, sun) > 1e-20f ? glm::normalize(sun) : glm::vec3(0.0f, 1.0f, 0.0f));
  setVec3(u.sunColor, glm::max(settings.sunColor, glm::vec3(0.0f)));
  setVec3(u.skyZenith, settings.skyZenith);
  setVec3(u.skyHorizon, settings.skyHorizon);

  glUniform1f(u.exposure, std::max(settings.exposure, 0.0f));
  glUniform1i(u.maxSteps, std::clamp(settings.maxSteps, 1, 4096));
  glUniform1i(u.maxInsideSteps, std::clamp(settings.maxInsideSteps, 1, 4096));
  glUniform1i(u.shadowSteps, std::clamp(settings.shadowSteps, 1, 4096));

  glDrawArrays(GL_TRIANGLES, 0, 3);
}

}  // namespace eddy
