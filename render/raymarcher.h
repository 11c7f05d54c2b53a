// Raymarcher: draws a FrameView's liquid surface (sphere tracing its SDF), its smoke and fire volumes (a
// single-scattering march in the same pass) and its solid bodies (analytic distances, traced in the same
// pass) with sky and ground into the currently bound framebuffer.
// Context-agnostic: it calls GL only through glad, so an OSMesa context and a GLFW window drive the same
// shader. Construct, upload and draw with the same GL context current (functions loaded by loadGlFunctions);
// destroy it while that context is still current.
#pragma once

#include <algorithm>
#include <array>
#include <cstdint>
#include <memory>
#include <unordered_map>
#include <vector>

#include <glm/mat3x3.hpp>
#include <glm/vec3.hpp>
#include <glm/vec4.hpp>

#include "engine/frame_view.h"
#include "engine/uniform_grid.h"
#include "render/overlays.h"
#include "render/render_settings.h"

namespace eddy {

class Raymarcher {
 public:
  // Compiles the embedded shaders (the default shaded variant now, other views and switches on first use);
  // throws std::runtime_error with the compiler log if they fail.
  Raymarcher();
  ~Raymarcher();
  Raymarcher(const Raymarcher&) = delete;
  Raymarcher& operator=(const Raymarcher&) = delete;

  // Copies frame.sdf into the 3D texture (reallocated only when the grid shape changes) and finds the box
  // around the surface that rays are traced in. A null or empty SDF, hasSurface == false, or no value below
  // two cells leaves only sky and ground to draw. Cost: one scan and one copy of the grid.
  // Also fills a texture of the lattice gradients around the surface (normals) and measures the field's
  // Lipschitz bound there (the step scale). Overlay data is left as it was.
  void uploadSdf(const FrameView& frame);
  // Takes frame.smoke, temperature and flame (those not null, on one lattice: a grid whose geometry differs
  // from the first one's is ignored): temperature and flame into GL_R32F 3D textures (reallocated only when
  // the shape changes), each field reduced to maxima over blocks of 4^3 cells, from which every draw finds
  // the box where the volume can contribute under its settings, and the smoke inside its non-zero box kept
  // for the draw, which puts it in a GL_RG32F texture together with its transmittance to the sun (computed
  // again only when the smoke, the sun's direction or the extinction changed). Null fields are not drawn, and
  // with none the volume code is not even in the shader. Cost: one scan and at most one copy per field.
  void uploadVolumes(const FrameView& frame);
  // Takes frame.bodies (all but planes, which the ground stands for; entries with a non-finite field, and
  // mesh bodies without a usable `sdf` lattice, are skipped) for the draws: the first kMaxBodies are drawn,
  // and the first frame with more says so once on stderr. They ride as uniforms; with none the shader holds
  // no body code. A mesh body's lattice goes into a GL_R32F 3D texture (linear filtering), one per distinct
  // lattice, kept across frames by the lattice's address, sdfId and geometry and uploaded again only when
  // one of them changes; at most kMaxMeshTextures distinct lattices per frame (mesh bodies of a further one
  // are not drawn, said once on stderr).
  void uploadBodies(const FrameView& frame);
  static constexpr int kMaxBodies = 16;       // must match kMaxBodies in assets/shaders/raymarch.frag
  static constexpr int kMaxMeshTextures = 4;  // must match kMaxMeshes there
  int bodyCount() const { return bodyCount_; }
  // How many mesh lattices were copied into textures since construction (the cache's misses).
  std::size_t meshUploads() const { return meshUploads_; }
  // uploadSdf, uploadVolumes, uploadBodies and what the enabled overlays of `settings` need (points, slice
  // field, arrows, bounds). Call again when the overlay toggles change, or the new overlays have no data yet.
  void upload(const FrameView& frame, const RenderSettings& settings);

  // Draws one frame into viewport (0, 0, width, height) of the bound framebuffer; aspect is width/height:
  // the raymarched scene, then the overlays that settings enables and upload() supplied.
  // Does not wait for the GPU; read back (or swap) to finish.
  void draw(const Camera& camera, const RenderSettings& settings, int width, int height);

  bool hasSurface() const { return hasSurface_; }
  // The Lipschitz bound the last upload measured (>= 1), and the one a frame with `settings` steps by.
  float measuredLipschitz() const { return measuredLipschitz_; }
  float lipschitz(const RenderSettings& s) const {
    return s.lipschitz > 0.0f ? std::max(s.lipschitz, 1e-3f) : measuredLipschitz_;
  }
  // Colour-map ranges of the last draw's overlays (for labels: the colour bar has no text).
  const OverlayInfo& overlayInfo() const { return overlays_->info(); }

 private:
  struct Program;  // one compiled shader variant and its uniform locations
  // Shader passes (EDDY_PASS): everything in one, or the shaded view split into background and liquid pixels.
  static constexpr int kAllPass = 0, kBackgroundPass = 1, kLiquidPass = 2;
  // The variant for a view, a pass and the switches that remove shader work (compiled in, see raymarch.frag);
  // `volume`: bit 0 smoke, bit 1 fire, bit 2 flame-weighted fire; `bodies`: bit k for BodyShape k present;
  // `meshes`: the mesh texture slots in use, 0 ... kMaxMeshTextures (all shaded view only).
  const Program& program(const RenderSettings& settings, int pass, int volume = 0, unsigned bodies = 0,
                         int meshes = 0);
  // Pixel rectangle [x0, x1) x [y0, y1) (GL's bottom-up rows) that holds the traced box's image; false when
  // it is off screen. The whole frame when the box reaches behind the eye.
  bool screenRectangle(const Camera& camera, int width, int height, int& x0, int& y0, int& x1, int& y1) const;
  void drawScene(const Camera& camera, const RenderSettings& settings, int width, int height);
  void uploadGradients(const UniformGrid<float>& grid, glm::ivec3 lo, glm::ivec3 hi);
  struct VolumePlan;
  void drawPass(const Program& program, const Camera& camera, const RenderSettings& settings, int width,
                int height, const VolumePlan& volume, bool bodies);

  // The volume work a frame with `settings` needs (compile-time switches of the shaded variant) and the world
  // box it is marched in; all false when there is nothing to draw.
  struct VolumePlan {
    bool smoke = false, fire = false, flame = false;
    glm::vec3 min{0.0f}, max{0.0f};
  };
  VolumePlan planVolume(const RenderSettings& settings) const;
  // Transmittance to the sun through the smoke at every lattice point of the smoke's box (smokeTexture_),
  // recomputed only when the smoke, the sun's direction or the extinction changed since the last time.
  void updateLight(const RenderSettings& settings);
  void setVolumeUniforms(const Program& program, const RenderSettings& settings,
                         const VolumePlan& plan) const;

  std::unordered_map<std::uint32_t, std::unique_ptr<Program>> programs_;  // by variant key, see program()
  unsigned vertexArray_ = 0, texture_ = 0, gradTexture_ = 0;
  std::unique_ptr<Overlays> overlays_;
  std::vector<glm::vec4> gradients_;    // staging for the gradient texture (RGBA32F: llvmpipe's fast path)
  glm::ivec3 gradLo_{0}, gradSize_{1};  // lattice box the gradient texture covers
  float measuredLipschitz_ = 1.0f, maxStep_ = 1e30f;
  GridShape textureShape_;
  GridGeometry geometry_;
  glm::vec3 activeMin_{0.0f}, activeMax_{0.0f};  // world box around the surface: where rays are traced
  bool hasSurface_ = false;

  // Volumes. One field's upload state: its texture, the shape allocated there, and the maxima of the field
  // over blocks of kBlock^3 cells (block b covers lattice points kBlock*b ... kBlock*(b+1), shared faces
  // included, so the trilinear field in its cells never exceeds the block's maximum).
  static constexpr int kBlock = 4;
  struct VolumeField {
    unsigned texture = 0;  // GL_R32F over the lattice; none for the smoke (it rides in smokeTexture_)
    GridShape allocated;
    bool present = false;
    std::vector<float> blockMax;
  };
  VolumeField smoke_, temperature_, flame_;
  GridGeometry volumeGeometry_;
  glm::ivec3 blocks_{0};                // block counts per axis
  float ambientTemperature_ = 293.15f;  // K
  // The smoke over the lattice box smokeLo_ + [0, smokeSize_), padded by a zero point on each side (for the
  // sun's transmittance), and the optical depth to the sun there; staging_: smoke and transmittance
  // interleaved for the texture.
  std::vector<float> smokeBox_, depth_, staging_;
  glm::ivec3 smokeLo_{0}, smokeSize_{0};
  // GL_RG32F over the smoke's box: the smoke (r) and its transmittance to the sun (g), one fetch per step.
  unsigned smokeTexture_ = 0, blackbodyTexture_ = 0;
  glm::ivec3 smokeTextureSize_{1};  // shape allocated in smokeTexture_
  bool lightValid_ = false;  // smokeTexture_ holds smokeBox_ and its transmittance for lightSun_, lightSigma_
  glm::vec3 lightSun_{0.0f};
  float lightSigma_ = 0.0f;

  // Bodies, packed as the shader's uniform arrays want them: A = (position, shape), B =
  // (size, thickness), C = (albedo, bounding radius), R = the world-to-body rotation; bodyShapes_: bit k for
  // BodyShape k.
  int bodyCount_ = 0;
  unsigned bodyShapes_ = 0;
  std::array<glm::vec4, kMaxBodies> bodyA_{}, bodyB_{}, bodyC_{};
  std::array<glm::mat3, kMaxBodies> bodyR_{};
  bool warnedBodies_ = false;  // the "more than kMaxBodies" note was printed

  // Mesh lattices, one texture each: the lattice it holds (address, sdfId, geometry) and when it was last
  // used (frame count). Per slot for the shader: lo = (lattice box min, spacing), hi = (box max, 0) in the
  // body frame, and tex = p * texScale + texOffset.
  struct MeshTexture {
    unsigned texture = 0;
    const UniformGrid<float>* grid = nullptr;
    std::uint64_t id = 0;
    GridGeometry geometry;
    GridShape allocated;
    std::uint64_t lastUse = 0;
  };
  // The slot holding `grid` (uploaded now unless it already does), or -1 when every slot holds another
  // lattice this frame uses.
  int meshSlot(const UniformGrid<float>& grid, std::uint64_t id);
  std::array<MeshTexture, kMaxMeshTextures> meshTextures_{};
  std::array<glm::vec4, kMaxMeshTextures> meshLo_{}, meshHi_{}, meshTexScale_{}, meshTexOffset_{};
  int meshSlots_ = 0;  // slots [0, meshSlots_) may be in use by this frame's bodies
  std::uint64_t uploadFrame_ = 0;
  std::size_t meshUploads_ = 0;
  bool warnedMeshes_ = false;  // the "more than kMaxMeshTextures lattices" note was printed
};

}  // namespace eddy
