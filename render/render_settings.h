// RenderSettings: every knob of the raymarched picture, with units and ranges, in one place.
// World units are the simulation's scene units; y is up. Plain data: copy freely, no GL needed.
#pragma once

#include <glm/vec3.hpp>

namespace eddy {

// What the fragment shader writes. Debug views share the same march, so they show what the shaded view sees.
enum class RenderView {
  Shaded,   // the liquid picture: sky, ground, shaded/refracting liquid, tone mapped
  Mask,     // coverage: white where a primary ray hits the liquid, black elsewhere (tests, compositing)
  Normals,  // surface normal at the hit mapped to colour (n * 0.5 + 0.5); background black
  Steps,    // heat map of primary-ray march steps (blue = few, red = maxSteps); shows where tracing is costly
};

// How the surface normal is sampled from the SDF grid (both read lattice central-difference gradients).
enum class NormalFilter {
  Trilinear,  // trilinear blend of lattice gradients (1 fetch): continuous normals, kinks at cell faces
  Tricubic,   // cubic B-spline of lattice gradients (8 fetches): smooth normals, no visible cell facets
};

// Field drawn on the slice overlay.
enum class SliceField {
  Off,
  Density,  // FrameView::density, sequential colour map (viridis-like) over [sliceMin, sliceMax]
  Sdf,      // FrameView::sdf, diverging colour map (blue inside, white at 0, red outside), symmetric range
  Temperature,  // FrameView::temperature (K above ambient), sequential map over [sliceMin, sliceMax]
  Smoke,        // FrameView::smoke (kg/m^3), sequential map
  Flame,        // FrameView::flame (W/m^3), sequential map
};

struct RenderSettings {
  int width = 640, height = 360;  // output size in pixels, each in [1, 16384]
  RenderView view = RenderView::Shaded;

  // Liquid optics. Transmittance through a path of length L inside is liquidColor^(absorption * L) per
  // channel (Beer-Lambert with sigma = -absorption * ln(liquidColor)): liquidColor is what survives
  // 1/absorption units.
  glm::vec3 liquidColor{0.35f, 0.65f, 0.9f};  // linear RGB, each in (0, 1]
  float absorption = 1.5f;                    // per world unit, >= 0 (0: clear liquid)
  float refractiveIndex = 1.33f;              // liquid / air, >= 1 (water 1.33)
  bool refraction = true;                     // false: opaque diffuse body instead of a second march inside
  float diffuse = 0.15f;                      // weight of the Lambert body colour, [0, 1]
  float shininess = 256.0f;                   // Blinn-Phong exponent of the sun highlight, >= 1

  // Environment.
  float groundHeight = -1.0f;                   // y of the ground plane (world units)
  float checkerSize = 0.25f;                    // edge of one ground checker square (world units), > 0
  glm::vec3 groundColorA{0.45f, 0.43f, 0.40f};  // linear RGB of the two checker colours
  glm::vec3 groundColorB{0.16f, 0.15f, 0.14f};
  bool groundShadow = true;                   // soft shadow of the liquid on the ground (extra march)
  glm::vec3 sunDirection{0.4f, 0.8f, 0.3f};   // towards the sun; normalised by the renderer
  glm::vec3 sunColor{2.6f, 2.45f, 2.2f};      // linear radiance of the sun light, >= 0
  glm::vec3 skyZenith{0.10f, 0.24f, 0.62f};   // linear RGB straight up
  glm::vec3 skyHorizon{0.55f, 0.65f, 0.80f};  // linear RGB at the horizon

  // Draw FrameView::bodies (the first Raymarcher::kMaxBodies that are not planes) as opaque solids with their
  // shadows; false (or no bodies): the picture without them.
  bool bodies = true;

  // Volumes: smoke and fire from FrameView::smoke, temperature and flame, marched along each primary ray in
  // the same pass as the liquid, front to back, up to the liquid's surface or the ground (model:
  // render/README.md, "Volumes"). Radiance is in the same linear units as the sunlit scene, so `exposure`
  // scales smoke and fire like everything else and the tone map rolls bright flame cores off towards white;
  // fireIntensity sets how bright fire is relative to the sun, exposure how bright the whole picture is.
  // Draw the volume fields a frame carries; false (or no fields): the surface-only picture.
  bool volumes = true;
  // Extinction per unit smoke concentration: sigma_t = smokeExtinction * smoke (1/m). Default: the mass
  // extinction coefficient of flame soot (~8.7 m^2/g). m^2/kg, [0, 1e7].
  float smokeExtinction = 8700.0f;
  float smokeAlbedo = 0.6f;  // single-scattering albedo sigma_s / sigma_t, [0, 1]; 0: pure absorber
  glm::vec3 smokeColor{1.0f, 1.0f, 1.0f};  // linear RGB multiplying the albedo per channel, each in [0, 1]
  float smokeAnisotropy = 0.0f;  // Henyey-Greenstein g of the sun's in-scattering, [-0.95, 0.95]; 0 isotropic
  float volumeStep = 1.0f;       // march step along the ray, in grid cells, [0.05, 16]
  int maxVolumeSteps = 192;  // step cap of a ray's volume march, [1, 4096]; longer paths take longer steps
  // Fire: emission per unit path length = fireIntensity * ((T - fireVisibleTemperature) /
  // fireTemperatureScale)^fireExponent * blackbodyColor(T) for absolute T = ambient + temperature grid above
  // the visible temperature, 0 below; attenuated by the smoke in front of it.
  float fireIntensity = 10.0f;            // linear radiance per metre of path at T = visible + scale, >= 0
  float fireVisibleTemperature = 798.0f;  // K, [0, 1e5]; no glow at or below (Draper point: 798 K)
  float fireTemperatureScale = 1000.0f;   // K, (0, 1e5]: the temperature excess where the law gives 1
  float fireExponent = 4.0f;  // growth of brightness with temperature, [0, 16] (4: Stefan-Boltzmann-like)
  // How much FrameView::flame gates emission, [0, 1]: the weight is (1 - w) + w * min(flame / reference, 1),
  // so 0 ignores the flame grid and 1 lets only burning regions glow.
  float fireFlameWeight = 0.0f;
  float fireFlameReference = 1.0e6f;  // heat release rate where the flame weight saturates, W/m^3, > 0

  // Output and cost.
  float exposure = 1.0f;  // multiplies linear radiance before tone mapping, > 0
  int maxSteps = 256;  // sphere-tracing step cap of a primary ray, [1, 4096]; a capped ray counts as a miss
  int maxInsideSteps = 48;   // step cap of the refracted march inside the liquid, [1, 4096]
  int shadowSteps = 24;      // step cap of the ground shadow march, [1, 4096]
  float hitEpsilon = 0.01f;  // hit when the sampled distance is below this many grid cells, (0, 1]
  NormalFilter normalFilter = NormalFilter::Tricubic;
  // Upper bound on |grad sdf| of the sampled field; each step is distance / lipschitz. 0: measured from the
  // grid at upload (exact for the trilinear field over the traced box, never below 1). >= 0.
  float lipschitz = 0.0f;

  // Debug overlays, each independent of the view and of the others; drawn over the picture in extra GL passes
  // (no depth test: they show through the liquid). Colour maps: render/colormap.h.
  bool showVortons = false;      // FrameView::vortonPositions as round points coloured by |omega|
  float vortonPointSize = 5.0f;  // pixels, [1, 64]
  float vortonOmegaMax = 0.0f;   // |omega| at the top of the map (1/s), >= 0; 0: the frame's maximum
  bool showTracers = false;      // FrameView::tracerPositions as points
  float tracerPointSize = 2.0f;  // pixels, [1, 64]
  glm::vec3 tracerColor{1.0f, 0.85f, 0.2f};
  SliceField slice = SliceField::Off;  // an axis-aligned slice through the field's grid, opaque
  int sliceAxis = 2;                   // normal of the slice plane: 0 x, 1 y, 2 z
  float slicePosition = 0.5f;          // where along sliceAxis, as a fraction of the grid's extent, [0, 1]
  float sliceMin = 0.0f,
        sliceMax = 0.0f;        // colour-map range; both 0: automatic (see Raymarcher::overlayInfo)
  bool showColorBar = true;     // the slice's colour map as a bar at the right edge (range: overlayInfo)
  bool showVelocity = false;    // FrameView::velocity as arrows on the slice plane (even when slice is Off)
  int velocityStride = 4;       // lattice points between arrows, [1, 64]
  float velocityScale = 0.05f;  // arrow length per unit of speed (world units per m/s), > 0
  bool showBounds = false;      // the SDF grid's box (else the density grid's) as lines
  glm::vec3 boundsColor{1.0f, 1.0f, 1.0f};
  // With showVelocity: each body's velocity as an arrow from its position (velocityScale per m/s, on the
  // arrows' colour map) and its angular velocity as a magenta arrow along the axis, as long as the rim speed
  // |omega| * (bounding radius) would be.
  bool showBodyVelocity = true;
};

}  // namespace eddy
