#include "render/raymarcher.h"

#include <glad/gl.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <string>

#include <glm/common.hpp>
#include <glm/exponential.hpp>
#include <glm/geometric.hpp>
#include <glm/gtc/quaternion.hpp>
#include <glm/gtc/type_ptr.hpp>
#include <glm/vec3.hpp>

#include "engine/parallel.h"
#include "render/blackbody.h"
#include "render/bodies.h"
#include "render/camera_math.h"
#include "render/gl_program.h"
#include "render/shaders/fullscreen_vert.h"
#include "render/shaders/raymarch_frag.h"

namespace eddy {

// A linked variant and its uniform locations, looked up once (names match assets/shaders/raymarch.frag; a
// uniform a variant compiled out is -1, which glUniform ignores).
struct Raymarcher::Program {
  GLuint id = 0;
  GLint resolution, eye, forward, right, up, pixelAngle;
  GLint sdf, hasSurface, gridMin, gridMax, texScale, texOffset, texel, spacing, hitEpsilon;
  GLint stepScale, maxStep, grad, gradScale, gradOffset, gradInvSize;
  GLint liquidColor, sigma, ior, diffuse, shininess;
  GLint groundHeight, checkerSize, groundA, groundB, sunDir, sunColor, skyZenith, skyHorizon;
  GLint exposure, maxSteps, maxInsideSteps, shadowSteps;
  GLint smoke, temperature, flame, blackbody;
  GLint volMin, volMax, volTexScale, volTexOffset, volStep, volMaxSteps, smokeScale, smokeOffset;
  GLint smokeExtinction, smokeAlbedo, phaseG, blackbodyMap, ambientTemperature, fireVisible, fireInvScale;
  GLint fireExponent, fireIntensity, flameWeight, flameInvReference;
  GLint bodyCount, bodyA, bodyB, bodyC, bodyR;
  GLint meshSdf[kMaxMeshTextures], meshLo, meshHi, meshTexScale, meshTexOffset;
  ~Program() {
    if (id) glDeleteProgram(id);
  }
};

namespace {

void setVec3(GLint location, const glm::vec3& v) {
  glUniform3f(location, v.x, v.y, v.z);
}

// Texture units: the SDF and its gradients first (as always), then the volume fields and the blackbody table,
// then the mesh bodies' lattices (kMaxMeshTextures of them).
constexpr int kSmokeUnit = 2, kTemperatureUnit = 3, kFlameUnit = 4, kBlackbodyUnit = 5, kMeshUnit = 6;
constexpr int kBlackbodyTexels = 512;

glm::vec3 sunDirection(const RenderSettings& settings) {
  const glm::vec3 sun = settings.sunDirection;
  return glm::dot(sun, sun) > 1e-20f ? glm::normalize(sun) : glm::vec3(0.0f, 1.0f, 0.0f);
}

}  // namespace

const Raymarcher::Program& Raymarcher::program(const RenderSettings& settings, int pass, int volume,
                                               unsigned bodies, int meshes) {
  const int view = std::clamp(static_cast<int>(settings.view), 0, 3);
  // The switches only change the shaded view; debug views share one variant each.
  const bool shaded = view == 0, refraction = shaded && settings.refraction,
             shadow = shaded && settings.groundShadow;
  const int normals = (view == 0 || view == 2) && settings.normalFilter == NormalFilter::Tricubic ? 1 : 0;
  // Volume switches (bit 0 smoke, 1 fire, 2 flame) only for the shaded view.
  volume = shaded ? (volume & 7) : 0;
  // Body shapes (bit k: BodyShape k; planes are the ground) likewise.
  bodies = shaded ? (bodies & 0x1FEu) : 0u;
  // Mesh texture slots: only with mesh bodies.
  meshes = (bodies & (1u << static_cast<int>(BodyShape::Mesh))) ? std::clamp(meshes, 1, kMaxMeshTextures) : 0;
  const std::uint32_t key =
      std::uint32_t((((view * 3 + pass) * 4 + (refraction ? 2 : 0) + (shadow ? 1 : 0)) * 2 + normals) * 8 +
                    volume) |
      (bodies << 10) | (std::uint32_t(meshes) << 19);
  std::unique_ptr<Program>& slot = programs_[key];
  if (slot) return *slot;

  // Defines go right after the #version line, which must stay first.
  const std::string fragment = afterVersionLine(
      shaders::k_raymarch_frag,
      "#define EDDY_VIEW " + std::to_string(view) + "\n#define EDDY_REFRACTION " + (refraction ? "1" : "0") +
          "\n#define EDDY_GROUND_SHADOW " + (shadow ? "1" : "0") + "\n#define EDDY_PASS " +
          std::to_string(pass) + "\n#define EDDY_NORMALS " + std::to_string(normals) + "\n" +
          (volume ? "#define EDDY_SMOKE " + std::to_string(volume & 1) + "\n#define EDDY_FIRE " +
                        std::to_string((volume >> 1) & 1) + "\n#define EDDY_FLAME " +
                        std::to_string((volume >> 2) & 1) + "\n"
                  : std::string()) +
          (bodies ? "#define EDDY_BODIES " + std::to_string(bodies) + "\n" : std::string()) +
          (meshes ? "#define EDDY_MESHES " + std::to_string(meshes) + "\n" : std::string()));
  auto p = std::make_unique<Program>();
  p->id = buildProgram(shaders::k_fullscreen_vert, fragment, "raymarch");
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
  p->stepScale = at("uStepScale"), p->maxStep = at("uMaxStep"), p->grad = at("uGrad");
  p->gradScale = at("uGradScale"), p->gradOffset = at("uGradOffset"), p->gradInvSize = at("uGradInvSize");
  p->smoke = at("uSmoke"), p->temperature = at("uTemperature");
  p->flame = at("uFlame"), p->blackbody = at("uBlackbody");
  p->volMin = at("uVolMin"), p->volMax = at("uVolMax"), p->volTexScale = at("uVolTexScale");
  p->volTexOffset = at("uVolTexOffset"), p->volStep = at("uVolStep"), p->volMaxSteps = at("uVolMaxSteps");
  p->smokeScale = at("uSmokeScale"), p->smokeOffset = at("uSmokeOffset");
  p->smokeExtinction = at("uSmokeExtinction"), p->smokeAlbedo = at("uSmokeAlbedo"), p->phaseG = at("uPhaseG");
  p->blackbodyMap = at("uBlackbodyMap"), p->ambientTemperature = at("uAmbientTemperature");
  p->fireVisible = at("uFireVisible"), p->fireInvScale = at("uFireInvScale");
  p->fireExponent = at("uFireExponent"), p->fireIntensity = at("uFireIntensity");
  p->flameWeight = at("uFlameWeight"), p->flameInvReference = at("uFlameInvReference");
  p->bodyCount = at("uBodyCount"), p->bodyA = at("uBodyA"), p->bodyB = at("uBodyB"), p->bodyC = at("uBodyC");
  p->bodyR = at("uBodyR");
  for (int m = 0; m < kMaxMeshTextures; ++m) p->meshSdf[m] = at(("uMeshSdf" + std::to_string(m)).c_str());
  p->meshLo = at("uMeshLo"), p->meshHi = at("uMeshHi"), p->meshTexScale = at("uMeshTexScale");
  p->meshTexOffset = at("uMeshTexOffset");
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
  glGenTextures(1, &gradTexture_);
  for (VolumeField* f : {&temperature_, &flame_}) glGenTextures(1, &f->texture);
  glGenTextures(1, &smokeTexture_);
  glGenTextures(1, &blackbodyTexture_);
  for (MeshTexture& m : meshTextures_) glGenTextures(1, &m.texture);
  // Linear filtering is the same trilinear basis as UniformGrid::sample; clamping keeps the box faces exact.
  // 1-texel placeholders so the samplers are always complete, even before the first surface arrives.
  const float far[4] = {1.0f, 0.0f, 0.0f, 0.0f};
  std::vector<GLuint> textures = {texture_, gradTexture_, temperature_.texture, flame_.texture,
                                  smokeTexture_};
  for (const MeshTexture& m : meshTextures_) textures.push_back(m.texture);
  for (const GLuint t : textures) {
    glBindTexture(GL_TEXTURE_3D, t);
    glTexParameteri(GL_TEXTURE_3D, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
    glTexParameteri(GL_TEXTURE_3D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
    glTexParameteri(GL_TEXTURE_3D, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
    glTexParameteri(GL_TEXTURE_3D, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
    glTexParameteri(GL_TEXTURE_3D, GL_TEXTURE_WRAP_R, GL_CLAMP_TO_EDGE);
    glTexParameteri(GL_TEXTURE_3D, GL_TEXTURE_BASE_LEVEL, 0);
    glTexParameteri(GL_TEXTURE_3D, GL_TEXTURE_MAX_LEVEL, 0);
  }
  glBindTexture(GL_TEXTURE_3D, texture_);
  glTexImage3D(GL_TEXTURE_3D, 0, GL_R32F, 1, 1, 1, 0, GL_RED, GL_FLOAT, far);
  textureShape_ = GridShape{1, 1, 1};
  glBindTexture(GL_TEXTURE_3D, gradTexture_);
  glTexImage3D(GL_TEXTURE_3D, 0, GL_RGBA32F, 1, 1, 1, 0, GL_RGBA, GL_FLOAT, far);
  const float empty[2] = {0.0f, 1.0f};  // no field; for the smoke: none, and full sunlight
  for (VolumeField* f : {&temperature_, &flame_}) {
    glBindTexture(GL_TEXTURE_3D, f->texture);
    glTexImage3D(GL_TEXTURE_3D, 0, GL_R32F, 1, 1, 1, 0, GL_RED, GL_FLOAT, empty);
    f->allocated = GridShape{1, 1, 1};
  }
  glBindTexture(GL_TEXTURE_3D, smokeTexture_);
  glTexImage3D(GL_TEXTURE_3D, 0, GL_RG32F, 1, 1, 1, 0, GL_RG, GL_FLOAT, empty);
  for (MeshTexture& m : meshTextures_) {
    glBindTexture(GL_TEXTURE_3D, m.texture);
    glTexImage3D(GL_TEXTURE_3D, 0, GL_R32F, 1, 1, 1, 0, GL_RED, GL_FLOAT, far);
    m.allocated = GridShape{1, 1, 1};
  }
  // The blackbody colour over u linear in 1/T (render/blackbody.h), tabulated once.
  std::vector<glm::vec3> table(kBlackbodyTexels);
  for (int i = 0; i < kBlackbodyTexels; ++i)
    table[std::size_t(i)] = blackbodyColor(blackbodyTableKelvin(double(i) / double(kBlackbodyTexels - 1)));
  glBindTexture(GL_TEXTURE_1D, blackbodyTexture_);
  glTexParameteri(GL_TEXTURE_1D, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
  glTexParameteri(GL_TEXTURE_1D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
  glTexParameteri(GL_TEXTURE_1D, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
  glTexParameteri(GL_TEXTURE_1D, GL_TEXTURE_BASE_LEVEL, 0);
  glTexParameteri(GL_TEXTURE_1D, GL_TEXTURE_MAX_LEVEL, 0);
  glTexImage1D(GL_TEXTURE_1D, 0, GL_RGB32F, kBlackbodyTexels, 0, GL_RGB, GL_FLOAT, table.data());
  glBindTexture(GL_TEXTURE_1D, 0);
  glBindTexture(GL_TEXTURE_3D, texture_);
  overlays_ = std::make_unique<Overlays>();
}

Raymarcher::~Raymarcher() {
  overlays_.reset();
  if (texture_) glDeleteTextures(1, &texture_);
  if (gradTexture_) glDeleteTextures(1, &gradTexture_);
  for (VolumeField* f : {&temperature_, &flame_})
    if (f->texture) glDeleteTextures(1, &f->texture);
  if (smokeTexture_) glDeleteTextures(1, &smokeTexture_);
  if (blackbodyTexture_) glDeleteTextures(1, &blackbodyTexture_);
  for (MeshTexture& m : meshTextures_)
    if (m.texture) glDeleteTextures(1, &m.texture);
  if (vertexArray_) glDeleteVertexArrays(1, &vertexArray_);
  programs_.clear();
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

// An upper bound on |grad f| of the trilinear field f over the cells of [lo, hi] that rays from outside
// cross. In a cell each partial derivative is affine along every coordinate line, so |grad f| is convex along
// them and peaks at a corner, where it is the norm of the one-sided differences along the cell's three edges
// meeting there. Over the 8 cells around a lattice point the axes choose their side independently, so the
// largest such norm at the point is sqrt(sum over axes of the larger squared forward/backward difference):
// exact, not a guess, and one pass of differences. Points deeper than 2 cells inside are skipped (their cells
// cannot reach the surface, and the medial axis there has |grad| up to sqrt(3)). Values above clampValue
// count as it: the shader never steps further than the clamp, so placeholder far values must not inflate the
// bound. Never below 1 (a true SDF's bound). beyondClamp: some value in the box exceeds clampValue.
float lipschitzBound(const UniformGrid<float>& grid, glm::ivec3 lo, glm::ivec3 hi, float clampValue,
                     bool& beyondClamp) {
  const int nx = grid.nx(), ny = grid.ny(), nz = grid.nz();
  const float deep = -2.0f * grid.spacing();
  const std::ptrdiff_t sy = nx, sz = std::ptrdiff_t(nx) * ny;
  // One z slice per task (llvmpipe's threads are idle during the upload); the max is order-independent.
  std::vector<float> sliceMax(std::size_t(std::max(hi.z - lo.z + 1, 0)), 0.0f);
  std::vector<char> sliceBeyond(sliceMax.size(), 0);
  parallel::forEach(0, sliceMax.size(), [&](std::size_t slice) {
    const int k = lo.z + int(slice);
    float maxSq = 0.0f;
    bool beyond = false;
    for (int j = lo.y; j <= hi.y; ++j) {
      const float* row = &grid[grid.index(0, j, k)];
      // Missing neighbours on the grid's faces repeat the point (a zero difference), as GL's clamp does.
      const std::ptrdiff_t ym = j > 0 ? -sy : 0, yp = j + 1 < ny ? sy : 0;
      const std::ptrdiff_t zm = k > 0 ? -sz : 0, zp = k + 1 < nz ? sz : 0;
      for (int i = lo.x; i <= hi.x; ++i) {
        const float* p = row + i;
        auto v = [&](std::ptrdiff_t o) { return std::min(p[o], clampValue); };
        beyond |= *p > clampValue;
        const float f = v(0);
        if (f < deep) continue;
        const float xm = i > 0 ? v(-1) - f : 0.0f, xp = i + 1 < nx ? v(1) - f : 0.0f;
        const float dym = v(ym) - f, dyp = v(yp) - f, dzm = v(zm) - f, dzp = v(zp) - f;
        const float sq =
            std::max(xm * xm, xp * xp) + std::max(dym * dym, dyp * dyp) + std::max(dzm * dzm, dzp * dzp);
        maxSq = std::max(maxSq, sq);
      }
    }
    sliceMax[slice] = maxSq;
    sliceBeyond[slice] = beyond;
  });
  float maxSq = 0.0f;
  for (std::size_t slice = 0; slice < sliceMax.size(); ++slice) {
    maxSq = std::max(maxSq, sliceMax[slice]);
    beyondClamp |= sliceBeyond[slice] != 0;
  }
  return std::max(1.0f, std::sqrt(maxSq) / grid.spacing());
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
  uploadR32F3D(texture_, geometry_.shape, grid->data(), textureShape_);
  bool beyondClamp = false;
  measuredLipschitz_ = lipschitzBound(
      *grid, lo, hi, frame.sdfMaxDistance > 0.0f ? frame.sdfMaxDistance : 3.4e38f, beyondClamp);
  // The sampled field of clamped values is what is traced, and its measured bound makes every step safe.
  // Values beyond the clamp (placeholders a solver left outside its band) are cut to it; in their cells the
  // traced field may then fall faster than the bound says, so steps stop sqrt(3) cells short of the clamp.
  // Without such values no cap is needed (a cap of the band alone cost ~15% of frame time in more steps).
  maxStep_ = beyondClamp
                 ? std::max(frame.sdfMaxDistance - 1.75f * geometry_.spacing, 0.5f * geometry_.spacing)
                 : 3.4e38f;
  uploadGradients(*grid, lo, hi);
}

void Raymarcher::upload(const FrameView& frame, const RenderSettings& settings) {
  uploadSdf(frame);
  uploadVolumes(frame);
  uploadBodies(frame);
  overlays_->upload(frame, settings);
}

namespace {

bool finite(glm::vec3 v) {
  return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z);
}

bool usableGrid(const UniformGrid<float>* grid) {
  return grid && !grid->empty() && grid->size() == grid->shape().count() && grid->spacing() > 0.0f;
}

}  // namespace

int Raymarcher::meshSlot(const UniformGrid<float>& grid, std::uint64_t id) {
  const auto holds = [&](const MeshTexture& m) {
    return m.grid == &grid && m.id == id && m.geometry == grid.geometry();
  };
  int slot = -1;
  for (int s = 0; s < kMaxMeshTextures && slot < 0; ++s)
    if (holds(meshTextures_[std::size_t(s)])) slot = s;
  if (slot < 0) {
    // The least recently used slot that this frame does not use yet (empty ones first).
    for (int s = 0; s < kMaxMeshTextures; ++s) {
      const MeshTexture& m = meshTextures_[std::size_t(s)];
      if (m.lastUse == uploadFrame_ && m.grid) continue;
      if (slot < 0 || m.lastUse < meshTextures_[std::size_t(slot)].lastUse) slot = s;
    }
    if (slot < 0) return -1;
    MeshTexture& m = meshTextures_[std::size_t(slot)];
    uploadR32F3D(m.texture, grid.shape(), grid.data(), m.allocated);
    glBindTexture(GL_TEXTURE_3D, texture_);
    m.grid = &grid, m.id = id, m.geometry = grid.geometry();
    ++meshUploads_;
    const GridGeometry& g = m.geometry;
    const glm::vec3 n(float(g.shape.nx), float(g.shape.ny), float(g.shape.nz));
    // tex = (lattice + 0.5) / n with lattice = (p - origin) / h: texel centres on lattice points.
    meshLo_[std::size_t(slot)] = glm::vec4(g.origin, g.spacing);
    meshHi_[std::size_t(slot)] = glm::vec4(g.extentMax(), 0.0f);
    meshTexScale_[std::size_t(slot)] = glm::vec4(1.0f / (g.spacing * n), 0.0f);
    meshTexOffset_[std::size_t(slot)] = glm::vec4((0.5f - g.origin / g.spacing) / n, 0.0f);
  }
  meshTextures_[std::size_t(slot)].lastUse = uploadFrame_;
  meshSlots_ = std::max(meshSlots_, slot + 1);
  return slot;
}

void Raymarcher::uploadBodies(const FrameView& frame) {
  bodyCount_ = 0;
  bodyShapes_ = 0;
  meshSlots_ = 0;
  ++uploadFrame_;
  std::size_t drawable = 0, unslotted = 0;
  for (const BodyView& b : frame.bodies) {
    const int shape = static_cast<int>(b.shape);
    if (shape <= static_cast<int>(BodyShape::Plane) || shape > static_cast<int>(BodyShape::Mesh)) continue;
    const glm::quat q = b.orientation;
    if (!finite(b.position) || !finite(b.size) || !std::isfinite(b.thickness) ||
        !(std::isfinite(q.w) && finite(glm::vec3(q.x, q.y, q.z))) || !(glm::dot(q, q) > 1e-20f))
      continue;
    const bool mesh = b.shape == BodyShape::Mesh;
    if (mesh && !(usableGrid(b.sdf) && b.sdf->nx() > 1 && b.sdf->ny() > 1 && b.sdf->nz() > 1)) continue;
    ++drawable;
    if (bodyCount_ == kMaxBodies) continue;
    // A mesh body's distance comes from its lattice's texture slot (in B.w, where the others keep thickness).
    float thickness = b.thickness;
    if (mesh) {
      const int slot = meshSlot(*b.sdf, b.sdfId);
      if (slot < 0) {
        ++unslotted;
        continue;
      }
      thickness = float(slot);
    }
    const std::size_t i = std::size_t(bodyCount_++);
    bodyShapes_ |= 1u << shape;
    // A margin on the bounding sphere: the march must reach the surface's epsilon shell inside it.
    const float radius = bodyBoundingRadius(b) * 1.001f + 1e-4f;
    bodyA_[i] = glm::vec4(b.position, float(shape));
    bodyB_[i] = glm::vec4(b.size, thickness);
    bodyC_[i] = glm::vec4(glm::clamp(b.color, glm::vec3(0.0f), glm::vec3(1.0f)), radius);
    bodyR_[i] = glm::mat3_cast(glm::conjugate(glm::normalize(q)));  // world to body
  }
  if (drawable > std::size_t(kMaxBodies) && !warnedBodies_) {
    warnedBodies_ = true;
    std::fprintf(stderr, "eddy render: the frame has %zu bodies; only the first %d are drawn\n", drawable,
                 kMaxBodies);
  }
  if (unslotted > 0 && !warnedMeshes_) {
    warnedMeshes_ = true;
    std::fprintf(stderr,
                 "eddy render: the frame's mesh bodies use more than %d distinct meshes; %zu mesh bodies are "
                 "not drawn\n",
                 kMaxMeshTextures, unslotted);
  }
}

namespace {

// Maxima of `grid` over blocks of `block`^3 cells: block (bx, by, bz) covers lattice points block * b ...
// block * (b + 1) on each axis (faces shared with the neighbours), so no trilinear value in its cells exceeds
// its maximum. One task per z layer of blocks, each writing only its own layer.
void blockMaxima(const UniformGrid<float>& grid, int block, glm::ivec3 blocks, std::vector<float>& out) {
  const int nx = grid.nx(), ny = grid.ny(), nz = grid.nz();
  out.assign(std::size_t(blocks.x) * std::size_t(blocks.y) * std::size_t(blocks.z), -3.4e38f);
  parallel::forEach(0, std::size_t(blocks.z), [&](std::size_t bz) {
    float* layer = out.data() + bz * std::size_t(blocks.x) * std::size_t(blocks.y);
    std::vector<float> row(std::size_t(blocks.x));
    const int k0 = int(bz) * block, k1 = std::min(k0 + block, nz - 1);
    for (int k = k0; k <= k1; ++k)
      for (int j = 0; j < ny; ++j) {
        const float* values = &grid[grid.index(0, j, k)];
        for (int bx = 0; bx < blocks.x; ++bx) {
          const int i1 = std::min((bx + 1) * block, nx - 1);
          float m = values[bx * block];
          for (int i = bx * block + 1; i <= i1; ++i) m = std::max(m, values[i]);
          row[std::size_t(bx)] = m;
        }
        // Point row j lies in block row j / block, and on a shared face also in the one below.
        for (int by = std::min(j / block, blocks.y - 1); by >= 0 && by * block <= j && j <= (by + 1) * block;
             --by)
          for (int bx = 0; bx < blocks.x; ++bx) {
            float& m = layer[std::size_t(by) * std::size_t(blocks.x) + std::size_t(bx)];
            m = std::max(m, row[std::size_t(bx)]);
          }
      }
  });
}

// exp(-x) for x >= 0 to ~5e-6 relative (far below 8-bit output), branch-free so the loop over a light box
// vectorises: 2^-t = 2^-k * 2^(0.5 - f) * 2^-0.5 with t = x log2(e) = k + f, the middle factor a degree-5
// Taylor polynomial on |0.5 - f| <= 0.5.
inline float expNegative(float x) {
  const float t = std::min(x * 1.44269504f, 125.0f);
  const int k = int(t);  // t >= 0: truncation is floor
  const float g = (0.5f - (t - float(k))) * 0.69314718f;
  const float poly =
      1.0f + g * (1.0f + g * (0.5f + g * (1.0f / 6.0f + g * (1.0f / 24.0f + g * (1.0f / 120.0f)))));
  return std::bit_cast<float>((127 - k) << 23) * poly * 0.70710678f;
}

// The lattice box [lo, hi] of the blocks whose maximum passes `active`; false when none does.
template <typename Active>
bool activeBlocks(const std::vector<float>& blockMax, glm::ivec3 blocks, Active active, glm::ivec3& lo,
                  glm::ivec3& hi) {
  lo = blocks;
  hi = glm::ivec3(-1);
  for (int bz = 0; bz < blocks.z; ++bz)
    for (int by = 0; by < blocks.y; ++by)
      for (int bx = 0; bx < blocks.x; ++bx)
        if (active(blockMax[std::size_t(bx) +
                            std::size_t(blocks.x) *
                                (std::size_t(by) + std::size_t(blocks.y) * std::size_t(bz))])) {
          lo = glm::min(lo, glm::ivec3(bx, by, bz));
          hi = glm::max(hi, glm::ivec3(bx, by, bz));
        }
  return hi.x >= 0;
}

}  // namespace

void Raymarcher::uploadVolumes(const FrameView& frame) {
  const UniformGrid<float>* grids[3] = {frame.smoke, frame.temperature, frame.flame};
  VolumeField* fields[3] = {&smoke_, &temperature_, &flame_};
  const UniformGrid<float>* first = nullptr;
  for (const UniformGrid<float>* g : grids)
    if (!first && usableGrid(g)) first = g;
  for (VolumeField* f : fields) f->present = false;
  lightValid_ = false;
  if (!first) return;
  volumeGeometry_ = first->geometry();
  ambientTemperature_ = frame.ambientTemperature;
  const GridShape& shape = volumeGeometry_.shape;
  // At least one block per axis, even on a single-point axis.
  blocks_ = glm::max(
      glm::ivec3((shape.nx - 2) / kBlock + 1, (shape.ny - 2) / kBlock + 1, (shape.nz - 2) / kBlock + 1),
      glm::ivec3(1));
  for (int n = 0; n < 3; ++n) {
    const UniformGrid<float>* g = grids[n];
    VolumeField& f = *fields[n];
    if (!usableGrid(g) || !(g->geometry() == volumeGeometry_)) continue;
    f.present = true;
    // The smoke goes up with the sun's transmittance at draw time (updateLight); the others as they are.
    if (f.texture) uploadR32F3D(f.texture, shape, g->data(), f.allocated);
    blockMaxima(*g, kBlock, blocks_, f.blockMax);
  }
  glBindTexture(GL_TEXTURE_3D, texture_);

  // The smoke inside the box of its non-zero blocks, kept for the sun's transmittance (recomputed at draw).
  smokeSize_ = glm::ivec3(0);
  glm::ivec3 lo, hi;
  if (!smoke_.present || !activeBlocks(
                             smoke_.blockMax, blocks_, [](float m) { return m > 0.0f; }, lo, hi))
    return;
  const glm::ivec3 last(shape.nx - 1, shape.ny - 1, shape.nz - 1);
  smokeLo_ = lo * kBlock;
  const glm::ivec3 top = glm::min((hi + 1) * kBlock, last);
  smokeSize_ = top - smokeLo_ + 1;
  // Padded by one zero point on every side, so the sweep's upstream reads need no bounds checks.
  const glm::ivec3 p = smokeSize_ + 2;
  smokeBox_.assign(std::size_t(p.x) * std::size_t(p.y) * std::size_t(p.z), 0.0f);
  const UniformGrid<float>& g = *frame.smoke;
  parallel::forEach(0, std::size_t(smokeSize_.z), [&](std::size_t z) {
    for (int y = 0; y < smokeSize_.y; ++y) {
      const float* from = &g[g.index(smokeLo_.x, smokeLo_.y + y, smokeLo_.z + int(z))];
      float* to = smokeBox_.data() + 1 + std::size_t(p.x) * (std::size_t(y + 1) + std::size_t(p.y) * (z + 1));
      for (int x = 0; x < smokeSize_.x; ++x) to[x] = std::max(from[x], 0.0f);
    }
  });
}

Raymarcher::VolumePlan Raymarcher::planVolume(const RenderSettings& settings) const {
  VolumePlan plan;
  if (!settings.volumes || settings.view != RenderView::Shaded) return plan;
  const GridShape& shape = volumeGeometry_.shape;
  const glm::ivec3 last(shape.nx - 1, shape.ny - 1, shape.nz - 1);
  glm::ivec3 lo(1 << 30), hi(-1);
  if (smoke_.present && settings.smokeExtinction > 0.0f && smokeSize_.x > 0) {
    plan.smoke = true;
    lo = smokeLo_;
    hi = smokeLo_ + smokeSize_ - 1;
  }
  glm::ivec3 blo, bhi;
  if (temperature_.present && settings.fireIntensity > 0.0f) {
    // Glows only where the absolute temperature passes the visible one.
    const float threshold = settings.fireVisibleTemperature - ambientTemperature_;
    plan.fire = activeBlocks(
        temperature_.blockMax, blocks_, [&](float m) { return m > threshold; }, blo, bhi);
    if (plan.fire) {
      lo = glm::min(lo, blo * kBlock);
      hi = glm::max(hi, glm::min((bhi + 1) * kBlock, last));
    }
    plan.flame = plan.fire && flame_.present && settings.fireFlameWeight > 0.0f;
  }
  if (!plan.smoke && !plan.fire) return plan;
  plan.min = volumeGeometry_.position(lo.x, lo.y, lo.z);
  plan.max = volumeGeometry_.position(hi.x, hi.y, hi.z);
  return plan;
}

void Raymarcher::updateLight(const RenderSettings& settings) {
  const glm::vec3 sun = sunDirection(settings);
  const float extinction = settings.smokeExtinction;
  if (lightValid_ && sun == lightSun_ && extinction == lightSigma_) return;
  // Optical depth to the sun, swept slice by slice from the sun's side along the axis the sun is most aligned
  // with: a point's ray towards the sun meets the previous slice one lattice step along that axis away, where
  // the depth is already known (bilinear in the slice; the zero padding around the box stands for the smoke-
  // free outside). Trapezoidal rule on the segment between them; transmittance exp(-depth). O(points), exact
  // along a lattice axis. The upstream point sits at the same offset from every point, so the bilinear
  // weights and offsets are constants of the sweep.
  const glm::ivec3 n = smokeSize_, padded = n + 2;
  const int a = std::abs(sun.x) >= std::abs(sun.y) && std::abs(sun.x) >= std::abs(sun.z) ? 0
                : std::abs(sun.y) >= std::abs(sun.z)                                     ? 1
                                                                                         : 2;
  const int b = (a + 1) % 3, c = (a + 2) % 3;
  const std::ptrdiff_t stride[3] = {1, padded.x, std::ptrdiff_t(padded.x) * padded.y};
  const float inv = 1.0f / std::abs(sun[a]);
  const float db = sun[b] * inv, dc = sun[c] * inv;  // lattice offset of the upstream point, each in [-1, 1]
  const int ob = int(std::floor(db)), oc = int(std::floor(dc));
  const float fb = db - float(ob), fc = dc - float(oc);
  const float w00 = (1.0f - fb) * (1.0f - fc), w10 = fb * (1.0f - fc), w01 = (1.0f - fb) * fc, w11 = fb * fc;
  const int dir = sun[a] > 0.0f ? 1 : -1;  // the sun is towards +a: sweep from the high slice down
  const std::ptrdiff_t up = dir * stride[a] + ob * stride[b] + oc * stride[c], sb = stride[b], sc = stride[c];
  // Half the segment's length times the extinction: the trapezoid's factor on the two smoke values.
  const float half = 0.5f * extinction * volumeGeometry_.spacing * inv;
  depth_.assign(smokeBox_.size(), 0.0f);
  const float* smoke = smokeBox_.data();
  float* depth = depth_.data();
  for (int step = 1; step < n[a]; ++step) {
    const int m = 1 + (dir > 0 ? n[a] - 1 - step : step);  // padded slice index
    parallel::forEach(0, std::size_t(n[c]), [&](std::size_t ic) {
      const std::ptrdiff_t row = m * stride[a] + (std::ptrdiff_t(ic) + 1) * sc + sb;
      for (int ib = 0; ib < n[b]; ++ib) {
        const std::ptrdiff_t at = row + ib * sb, q = at + up;
        const float upDepth =
            w00 * depth[q] + w10 * depth[q + sb] + w01 * depth[q + sc] + w11 * depth[q + sb + sc];
        const float upSmoke =
            w00 * smoke[q] + w10 * smoke[q + sb] + w01 * smoke[q + sc] + w11 * smoke[q + sb + sc];
        depth[at] = upDepth + half * (smoke[at] + upSmoke);
      }
    });
  }
  // Smoke and transmittance of the box's interior interleaved, x fastest, as the RG texture wants them.
  staging_.resize(2 * std::size_t(n.x) * std::size_t(n.y) * std::size_t(n.z));
  parallel::forEach(0, std::size_t(n.z), [&](std::size_t z) {
    for (int y = 0; y < n.y; ++y) {
      const std::ptrdiff_t from = 1 + stride[1] * (y + 1) + stride[2] * std::ptrdiff_t(z + 1);
      float* to = staging_.data() + 2 * std::size_t(n.x) * (std::size_t(y) + std::size_t(n.y) * z);
      for (int x = 0; x < n.x; ++x) {
        to[2 * x] = smoke[from + x];
        to[2 * x + 1] = expNegative(depth[from + x]);
      }
    }
  });
  glBindTexture(GL_TEXTURE_3D, smokeTexture_);
  glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
  if (n == smokeTextureSize_) {
    glTexSubImage3D(GL_TEXTURE_3D, 0, 0, 0, 0, n.x, n.y, n.z, GL_RG, GL_FLOAT, staging_.data());
  } else {
    glTexImage3D(GL_TEXTURE_3D, 0, GL_RG32F, n.x, n.y, n.z, 0, GL_RG, GL_FLOAT, staging_.data());
    smokeTextureSize_ = n;
  }
  glBindTexture(GL_TEXTURE_3D, texture_);
  lightValid_ = true;
  lightSun_ = sun;
  lightSigma_ = extinction;
}

void Raymarcher::setVolumeUniforms(const Program& u, const RenderSettings& settings,
                                   const VolumePlan& plan) const {
  const GridShape& s = volumeGeometry_.shape;
  const glm::vec3 n(float(s.nx), float(s.ny), float(s.nz));
  const float h = volumeGeometry_.spacing;
  glUniform1i(u.smoke, kSmokeUnit);
  glUniform1i(u.temperature, kTemperatureUnit);
  glUniform1i(u.flame, kFlameUnit);
  glUniform1i(u.blackbody, kBlackbodyUnit);
  setVec3(u.volMin, plan.min);
  setVec3(u.volMax, plan.max);
  setVec3(u.volTexScale, 1.0f / (h * n));
  setVec3(u.volTexOffset, (0.5f - volumeGeometry_.origin / h) / n);
  glUniform1f(u.volStep, std::clamp(settings.volumeStep, 0.05f, 16.0f) * h);
  glUniform1i(u.volMaxSteps, std::clamp(settings.maxVolumeSteps, 1, 4096));
  // smokeTexel = lattice - smokeLo + 0.5 over the box's size.
  const glm::vec3 box = glm::vec3(glm::max(smokeTextureSize_, glm::ivec3(1)));
  setVec3(u.smokeScale, 1.0f / (h * box));
  setVec3(u.smokeOffset, (0.5f - volumeGeometry_.origin / h - glm::vec3(smokeLo_)) / box);
  glUniform1f(u.smokeExtinction, std::max(settings.smokeExtinction, 0.0f));
  setVec3(u.smokeAlbedo, std::clamp(settings.smokeAlbedo, 0.0f, 1.0f) *
                             glm::clamp(settings.smokeColor, glm::vec3(0.0f), glm::vec3(1.0f)));
  glUniform1f(u.phaseG, std::clamp(settings.smokeAnisotropy, -0.95f, 0.95f));
  // texel coordinate = (0.5 + (N - 1) u) / N with u = (1/Tmin - 1/T) / (1/Tmin - 1/Tmax).
  const double span = 1.0 / kBlackbodyMinKelvin - 1.0 / kBlackbodyMaxKelvin, texels = kBlackbodyTexels;
  glUniform2f(u.blackbodyMap, float((0.5 + (texels - 1.0) / (kBlackbodyMinKelvin * span)) / texels),
              float((texels - 1.0) / (span * texels)));
  glUniform1f(u.ambientTemperature, ambientTemperature_);
  glUniform1f(u.fireVisible, settings.fireVisibleTemperature);
  glUniform1f(u.fireInvScale, 1.0f / std::max(settings.fireTemperatureScale, 1e-3f));
  glUniform1f(u.fireExponent, std::clamp(settings.fireExponent, 0.0f, 16.0f));
  glUniform1f(u.fireIntensity, std::max(settings.fireIntensity, 0.0f));
  glUniform1f(u.flameWeight, std::clamp(settings.fireFlameWeight, 0.0f, 1.0f));
  glUniform1f(u.flameInvReference, 1.0f / std::max(settings.fireFlameReference, 1e-6f));
}

void Raymarcher::uploadGradients(const UniformGrid<float>& grid, glm::ivec3 lo, glm::ivec3 hi) {
  // The B-spline reads lattice points up to 2 away from a sample point's cell, which lies inside [lo, hi].
  const int nx = grid.nx(), ny = grid.ny(), nz = grid.nz();
  lo = glm::max(lo - 2, glm::ivec3(0));
  hi = glm::min(hi + 2, glm::ivec3(nx - 1, ny - 1, nz - 1));
  const glm::ivec3 n = hi - lo + 1;
  gradients_.resize(std::size_t(n.x) * std::size_t(n.y) * std::size_t(n.z));
  // Central differences (one-sided on the grid's faces, like UniformGrid::gradientAt) without the 1/(2h):
  // only the direction is used.
  const std::ptrdiff_t sy = nx, sz = std::ptrdiff_t(nx) * ny;
  parallel::forEach(0, std::size_t(n.z), [&](std::size_t slice) {
    const int k = lo.z + int(slice);
    glm::vec4* out = gradients_.data() + slice * std::size_t(n.x) * std::size_t(n.y);
    for (int j = lo.y; j <= hi.y; ++j) {
      const float* row = &grid[grid.index(0, j, k)];
      const std::ptrdiff_t ym = j > 0 ? -sy : 0, yp = j + 1 < ny ? sy : 0;
      const std::ptrdiff_t zm = k > 0 ? -sz : 0, zp = k + 1 < nz ? sz : 0;
      const float wy = (ym && yp) ? 1.0f : 2.0f, wz = (zm && zp) ? 1.0f : 2.0f;
      for (int i = lo.x; i <= hi.x; ++i) {
        const float* p = row + i;
        const float gx = i == 0 ? 2.0f * (p[1] - p[0]) : i + 1 == nx ? 2.0f * (p[0] - p[-1]) : p[1] - p[-1];
        *out++ = glm::vec4(gx, wy * (p[yp] - p[ym]), wz * (p[zp] - p[zm]), 0.0f);
      }
    }
  });
  glBindTexture(GL_TEXTURE_3D, gradTexture_);
  if (n == gradSize_) {
    glTexSubImage3D(GL_TEXTURE_3D, 0, 0, 0, 0, n.x, n.y, n.z, GL_RGBA, GL_FLOAT, gradients_.data());
  } else {
    glTexImage3D(GL_TEXTURE_3D, 0, GL_RGBA32F, n.x, n.y, n.z, 0, GL_RGBA, GL_FLOAT, gradients_.data());
    gradSize_ = n;
  }
  gradLo_ = lo;
  glBindTexture(GL_TEXTURE_3D, texture_);
}

void Raymarcher::draw(const Camera& camera, const RenderSettings& settings, int width, int height) {
  drawScene(camera, settings, width, height);
  overlays_->draw(camera, settings, width, height);
}

void Raymarcher::drawScene(const Camera& camera, const RenderSettings& settings, int width, int height) {
  glViewport(0, 0, width, height);
  glDisable(GL_DEPTH_TEST);
  glDisable(GL_BLEND);
  glBindVertexArray(vertexArray_);
  const VolumePlan plan = planVolume(settings);
  const int volume = (plan.smoke ? 1 : 0) | (plan.fire ? 2 : 0) | (plan.flame ? 4 : 0);
  if (volume) {
    if (plan.smoke) updateLight(settings);
    const std::pair<int, GLuint> units[] = {
        {kSmokeUnit, smokeTexture_}, {kTemperatureUnit, temperature_.texture}, {kFlameUnit, flame_.texture}};
    for (const auto& [unit, texture] : units) {
      glActiveTexture(GLenum(GL_TEXTURE0 + unit));
      glBindTexture(GL_TEXTURE_3D, texture);
    }
    glActiveTexture(GLenum(GL_TEXTURE0 + kBlackbodyUnit));
    glBindTexture(GL_TEXTURE_1D, blackbodyTexture_);
  }
  if (settings.bodies && meshSlots_ > 0)
    for (int m = 0; m < meshSlots_; ++m) {
      glActiveTexture(GLenum(GL_TEXTURE0 + kMeshUnit + m));
      glBindTexture(GL_TEXTURE_3D, meshTextures_[std::size_t(m)].texture);
    }
  glActiveTexture(GL_TEXTURE1);
  glBindTexture(GL_TEXTURE_3D, gradTexture_);
  glActiveTexture(GL_TEXTURE0);
  glBindTexture(GL_TEXTURE_3D, texture_);
  if (settings.view != RenderView::Shaded) {
    drawPass(program(settings, kAllPass), camera, settings, width, height, plan, false);
    return;
  }
  const unsigned bodies = settings.bodies && bodyCount_ > 0 ? bodyShapes_ : 0u;
  // llvmpipe pays for every instruction of a shader on every pixel, taken branch or not, but the scissor test
  // culls whole pixels before shading. So the full liquid shader runs only inside the screen rectangle of the
  // traced box, and everywhere else a background-only variant (liquid pixels discarded) draws first.
  drawPass(program(settings, kBackgroundPass, volume, bodies, meshSlots_), camera, settings, width, height,
           plan, bodies != 0);
  if (!hasSurface_) return;
  int x0 = 0, y0 = 0, x1 = width, y1 = height;
  if (!screenRectangle(camera, width, height, x0, y0, x1, y1)) return;  // box off screen
  glEnable(GL_SCISSOR_TEST);
  glScissor(x0, y0, x1 - x0, y1 - y0);
  drawPass(program(settings, kLiquidPass, volume, bodies, meshSlots_), camera, settings, width, height, plan,
           bodies != 0);
  glDisable(GL_SCISSOR_TEST);
}

bool Raymarcher::screenRectangle(const Camera& camera, int width, int height, int& x0, int& y0, int& x1,
                                 int& y1) const {
  glm::vec3 forward, right, up;
  cameraBasis(camera, forward, right, up);
  const float tanHalf = tanHalfFov(camera);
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
                          int height, const VolumePlan& volume, bool bodies) {
  glUseProgram(u.id);
  glUniform1i(u.sdf, 0);
  glUniform1i(u.grad, 1);

  glm::vec3 forward, right, up;
  cameraBasis(camera, forward, right, up);
  const float tanHalf = tanHalfFov(camera);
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
    glUniform1f(u.stepScale, 1.0f / lipschitz(settings));
    glUniform1f(u.maxStep, maxStep_);
    // gradTexel = lattice - gradLo + 0.5 with lattice = (world - origin) / h.
    setVec3(u.gradScale, glm::vec3(1.0f / h));
    setVec3(u.gradOffset, 0.5f - geometry_.origin / h - glm::vec3(gradLo_));
    setVec3(u.gradInvSize, 1.0f / glm::vec3(gradSize_));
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
  setVec3(u.sunDir, sunDirection(settings));
  setVec3(u.sunColor, glm::max(settings.sunColor, glm::vec3(0.0f)));
  setVec3(u.skyZenith, settings.skyZenith);
  setVec3(u.skyHorizon, settings.skyHorizon);

  glUniform1f(u.exposure, std::max(settings.exposure, 0.0f));
  glUniform1i(u.maxSteps, std::clamp(settings.maxSteps, 1, 4096));
  glUniform1i(u.maxInsideSteps, std::clamp(settings.maxInsideSteps, 1, 4096));
  glUniform1i(u.shadowSteps, std::clamp(settings.shadowSteps, 1, 4096));
  if (volume.smoke || volume.fire) setVolumeUniforms(u, settings, volume);
  if (bodies) {
    glUniform1i(u.bodyCount, bodyCount_);
    glUniform4fv(u.bodyA, bodyCount_, glm::value_ptr(bodyA_[0]));
    glUniform4fv(u.bodyB, bodyCount_, glm::value_ptr(bodyB_[0]));
    glUniform4fv(u.bodyC, bodyCount_, glm::value_ptr(bodyC_[0]));
    glUniformMatrix3fv(u.bodyR, bodyCount_, GL_FALSE, glm::value_ptr(bodyR_[0]));
    if (meshSlots_ > 0) {
      for (int m = 0; m < kMaxMeshTextures; ++m) glUniform1i(u.meshSdf[m], kMeshUnit + m);
      glUniform4fv(u.meshLo, meshSlots_, glm::value_ptr(meshLo_[0]));
      glUniform4fv(u.meshHi, meshSlots_, glm::value_ptr(meshHi_[0]));
      glUniform4fv(u.meshTexScale, meshSlots_, glm::value_ptr(meshTexScale_[0]));
      glUniform4fv(u.meshTexOffset, meshSlots_, glm::value_ptr(meshTexOffset_[0]));
    }
  }

  glDrawArrays(GL_TRIANGLES, 0, 3);
}

}  // namespace eddy
