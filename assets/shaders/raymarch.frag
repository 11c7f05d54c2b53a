#version 330 core
// Sphere-traces the liquid's signed distance field (a GL_R32F 3D texture, negative inside) and shades liquid,
// a checkered ground plane and a procedural sky. Host side: render/raymarcher.cpp (uniform names must match).
// World units throughout; y is up. Output is display-ready RGBA (tone mapped, sRGB-ish gamma) for the shaded view.
//
// llvmpipe runs every branch of a shader under lane masks (only loops stop early once all lanes are done), so
// code behind a uniform `if` still costs. Switches that remove work are therefore compile-time variants, which
// the host defines after the #version line: EDDY_VIEW (RenderView: 0 shaded, 1 mask, 2 normals, 3 steps),
// EDDY_REFRACTION and EDDY_GROUND_SHADOW (0/1), EDDY_PASS (below), EDDY_NORMALS (NormalFilter: 0 trilinear,
// 1 tricubic B-spline), and the volume switches EDDY_SMOKE, EDDY_FIRE, EDDY_FLAME (0/1; shaded view only). With
// all three 0 the volume code is not compiled at all: the surface-only picture is exactly what it was before
// volumes existed. And each expensive piece has one call site. EDDY_BODIES is the set of body shapes the frame
// holds (bit k set: BodyShape k, engine/frame_view.h; shaded view only): each shape's distance is compiled only
// when present, and with 0 no body code exists at all. EDDY_MESHES (1 ... kMaxMeshes, with mesh bodies) is how
// many mesh lattice textures the frame binds.
#ifndef EDDY_VIEW
#define EDDY_VIEW 0
#endif
#ifndef EDDY_REFRACTION
#define EDDY_REFRACTION 1
#endif
#ifndef EDDY_GROUND_SHADOW
#define EDDY_GROUND_SHADOW 1
#endif
#ifndef EDDY_NORMALS
#define EDDY_NORMALS 1
#endif
#ifndef EDDY_SMOKE
#define EDDY_SMOKE 0
#endif
#ifndef EDDY_FIRE
#define EDDY_FIRE 0
#endif
#ifndef EDDY_FLAME
#define EDDY_FLAME 0  // only with EDDY_FIRE
#endif
#ifndef EDDY_BODIES
#define EDDY_BODIES 0
#endif
#ifndef EDDY_MESHES
#define EDDY_MESHES 0
#endif
#ifndef EDDY_PASS
#define EDDY_PASS 0  // 0: every pixel; 1: background only (liquid pixels discarded); 2: liquid only
#endif

out vec4 fragColor;

// Camera: pixel ray = normalize(uForward + ndc.x * uRight + ndc.y * uUp); uRight/uUp carry tan(fov/2) and aspect.
uniform vec2 uResolution;
uniform vec3 uEye;
uniform vec3 uForward;
uniform vec3 uRight;
uniform vec3 uUp;
uniform float uPixelAngle;  // radians per pixel, for distance-based ground anti-aliasing

// SDF volume. Texel centres sit on lattice points: tex = world * uTexScale + uTexOffset.
uniform sampler3D uSdf;
uniform bool uHasSurface;
uniform vec3 uGridMin;  // world box that holds the surface (a sub-box of the grid); rays are traced only inside
uniform vec3 uGridMax;
uniform vec3 uTexScale;
uniform vec3 uTexOffset;
uniform vec3 uTexel;         // one texel in texture coordinates (1/n per axis)
uniform float uSpacing;      // grid cell size (world)
uniform float uHitEpsilon;   // hit threshold (world)
uniform float uStepScale;    // 1 / (Lipschitz bound of the sampled field): a step never passes the surface
uniform float uMaxStep;      // largest single step (world): far values are clamped to it

// Lattice gradients of the SDF (central differences, RGB) over a sub-box around the surface, one texel per
// lattice point: gradTexel = world * uGradScale + uGradOffset (in texels, texel centres at +0.5).
uniform sampler3D uGrad;
uniform vec3 uGradScale;
uniform vec3 uGradOffset;
uniform vec3 uGradInvSize;  // 1 / texel count per axis

// Liquid.
uniform vec3 uLiquidColor;
uniform vec3 uSigma;  // Beer-Lambert: transmittance = exp2(-uSigma * length)
uniform float uIor;
uniform float uDiffuse;
uniform float uShininess;

// Environment.
uniform float uGroundHeight;
uniform float uCheckerSize;
uniform vec3 uGroundA;
uniform vec3 uGroundB;
uniform vec3 uSunDir;  // normalised, towards the sun
uniform vec3 uSunColor;
uniform vec3 uSkyZenith;
uniform vec3 uSkyHorizon;

#if EDDY_SMOKE || EDDY_FIRE
// Volume fields, all on one lattice. The march runs over [uVolMin, uVolMax], the world box of the cells where
// some field can contribute; temperature and flame are GL_R32F 3D textures over the whole lattice:
// volTex = world * uVolTexScale + uVolTexOffset.
uniform vec3 uVolMin;
uniform vec3 uVolMax;
uniform vec3 uVolTexScale;
uniform vec3 uVolTexOffset;
uniform float uVolStep;  // world length of a step
uniform int uVolMaxSteps;
#endif
#if EDDY_SMOKE
// Smoke concentration (r) and the transmittance from each lattice point to the sun through the smoke (g), one
// GL_RG32F fetch for both, over the lattice box that holds the smoke:
// smokeTex = world * uSmokeScale + uSmokeOffset.
uniform sampler3D uSmoke;
uniform vec3 uSmokeScale;
uniform vec3 uSmokeOffset;
uniform float uSmokeExtinction;  // sigma_t per unit concentration
uniform vec3 uSmokeAlbedo;       // albedo * smoke colour, per channel
uniform float uPhaseG;           // Henyey-Greenstein g
#endif
#if EDDY_FIRE
uniform sampler3D uTemperature;    // K above ambient
uniform sampler1D uBlackbody;      // linear sRGB, max channel 1, over u linear in 1/T (render/blackbody.h)
uniform vec2 uBlackbodyMap;        // u = uBlackbodyMap.x - uBlackbodyMap.y / T, at texel centres
uniform float uAmbientTemperature; // K
uniform float uFireVisible;        // K
uniform float uFireInvScale;       // 1/K
uniform float uFireExponent;
uniform float uFireIntensity;      // radiance per world unit of path
#endif
#if EDDY_FLAME
uniform sampler3D uFlame;          // heat release rate per volume
uniform float uFlameWeight;
uniform float uFlameInvReference;
#endif

uniform float uExposure;
uniform int uMaxSteps;
uniform int uMaxInsideSteps;
uniform int uShadowSteps;

#if EDDY_BODIES
// Solid bodies (render/raymarcher.cpp packs them; at most kMaxBodies). Per body: A = (position, shape),
// B = (size, thickness), C = (albedo, bounding-sphere radius around the position), R = world-to-body rotation
// (p = R * (x - position)).
#define kMaxBodies 16
uniform int uBodyCount;
uniform vec4 uBodyA[kMaxBodies];
uniform vec4 uBodyB[kMaxBodies];
uniform vec4 uBodyC[kMaxBodies];
uniform mat3 uBodyR[kMaxBodies];
#if (EDDY_BODIES & 256) != 0
// Mesh bodies: each lattice's signed distance in its body's frame, a GL_R32F 3D texture per distinct lattice
// (render/raymarcher.cpp keeps at most kMaxMeshes); a mesh body's B.w names its slot. Per slot: Lo = (the
// lattice box's min corner, spacing), Hi = (its max corner, 0), tex = p * TexScale + TexOffset (texel centres
// on lattice points).
#define kMaxMeshes 4
uniform sampler3D uMeshSdf0;
#if EDDY_MESHES > 1
uniform sampler3D uMeshSdf1;
#endif
#if EDDY_MESHES > 2
uniform sampler3D uMeshSdf2;
#endif
#if EDDY_MESHES > 3
uniform sampler3D uMeshSdf3;
#endif
uniform vec4 uMeshLo[kMaxMeshes];
uniform vec4 uMeshHi[kMaxMeshes];
uniform vec4 uMeshTexScale[kMaxMeshes];
uniform vec4 uMeshTexOffset[kMaxMeshes];
#endif
#endif

const float kPi = 3.14159265;
const float kNoHit = -1.0;
const float kBentSpread = 12.0;  // footprint growth of reflected/refracted rays (a ball lens magnifies ~this much)

float sdf(vec3 p) { return texture(uSdf, p * uTexScale + uTexOffset).r; }

// Trilinear interpolation of the lattice central-difference gradients: one RGB fetch, continuous normals, and the
// same field the 6-tap central difference of the trilinear SDF gives, at a sixth of the fetches.
vec3 gradLinear(vec3 p) { return texture(uGrad, (p * uGradScale + uGradOffset) * uGradInvSize).rgb; }

// Tricubic B-spline of the lattice gradients with 8 trilinear fetches (Sigg & Hadwiger, GPU Gems 2 ch. 20): the
// normal's derivative is continuous too, so highlights and refraction do not show the cell faces.
vec3 gradTricubic(vec3 p) {
  vec3 x = p * uGradScale + uGradOffset - 0.5;  // texel-centre coordinates
  vec3 i = floor(x), f = x - i, f2 = f * f, f3 = f2 * f, g = 1.0 - f;
  vec3 w0 = g * g * g, w1 = 4.0 - 6.0 * f2 + 3.0 * f3, w3 = f3;  // times 6; w2 = 6 - the others
  vec3 g0 = w0 + w1, g1 = 6.0 - g0;
  vec3 h0 = (i - 0.5 + w1 / g0) * uGradInvSize, h1 = (i + 1.5 + w3 / g1) * uGradInvSize;
  g0 /= 6.0;
  g1 = 1.0 - g0;
  vec3 a = mix(texture(uGrad, vec3(h1.x, h0.y, h0.z)).rgb, texture(uGrad, h0).rgb, g0.x);
  vec3 b = mix(texture(uGrad, vec3(h1.x, h1.y, h0.z)).rgb, texture(uGrad, vec3(h0.x, h1.y, h0.z)).rgb, g0.x);
  vec3 c = mix(texture(uGrad, vec3(h1.x, h0.y, h1.z)).rgb, texture(uGrad, vec3(h0.x, h0.y, h1.z)).rgb, g0.x);
  vec3 d = mix(texture(uGrad, h1).rgb, texture(uGrad, vec3(h0.x, h1.y, h1.z)).rgb, g0.x);
  return mix(mix(c, d, g1.y), mix(a, b, g1.y), g0.z);
}

vec3 safeNormalize(vec3 g, vec3 fallback) {
  float len = length(g);
  return len > 1e-12 ? g / len : fallback;  // a flat spot (no gradient) must not produce NaN
}

// The visible normal, filtered as EDDY_NORMALS says.
vec3 sdfNormal(vec3 p, vec3 fallback) {
#if EDDY_NORMALS == 1
  return safeNormalize(gradTricubic(p), fallback);
#else
  return safeNormalize(gradLinear(p), fallback);
#endif
}

// Ray parameter interval [near, far] inside the traced box (slab test), near >= 0; empty when near > far.
vec2 gridInterval(vec3 ro, vec3 rd) {
  // Avoid 0 * inf = NaN for axis-parallel rays.
  vec3 safeRd = mix(rd, vec3(1e-9), lessThan(abs(rd), vec3(1e-9)));
  vec3 inv = 1.0 / safeRd;
  vec3 t0 = (uGridMin - ro) * inv, t1 = (uGridMax - ro) * inv;
  vec3 tn = min(t0, t1), tf = max(t0, t1);
  return vec2(max(max(tn.x, tn.y), max(tn.z, 0.0)), min(min(tf.x, tf.y), tf.z));
}

// Sphere tracing from outside: each step is the sampled distance over the field's Lipschitz bound (measured on the
// host over the traced box), so the sampled field cannot reach zero within it: the ray never passes the surface.
// A clamped SDF only under-reports distance; uMaxStep clamps values no one vouches for (huge or placeholder).
float traceSurface(vec3 ro, vec3 rd, vec2 range, int maxSteps, out int steps) {
  float t = range.x;
  steps = 0;
  for (int i = 0; i < maxSteps; ++i) {
    steps = i + 1;
    float d = sdf(ro + rd * t);
    if (d < uHitEpsilon) return t;
    t += min(d, uMaxStep) * uStepScale;
    if (t > range.y) return kNoHit;
  }
  return kNoHit;  // out of steps: treat as a miss (grazing rays), never as a false hit
}

bool groundHit(vec3 ro, vec3 rd, out float t) {
  t = rd.y < -1e-6 ? (uGroundHeight - ro.y) / rd.y : -1.0;
  return t > 0.0;
}

#if EDDY_BODIES
// The bodies' signed distances, positive outside the solid, exactly as the simulation defines them
// (sim/bodies/shapes.h) in the body's frame.
float sdBox(vec3 p, vec3 b) {
  vec3 q = abs(p) - b;
  return length(max(q, 0.0)) + min(max(q.x, max(q.y, q.z)), 0.0);
}

// Per shape, in the body's frame p, with b = (size, thickness).
float sdSphere(vec3 p, vec4 b) { return length(p) - b.x; }
float sdCapsule(vec3 p, vec4 b) {
  p.y -= clamp(p.y, -b.y, b.y);
  return length(p) - b.x;
}
float sdCylinder(vec3 p, vec4 b) {
  vec2 d = abs(vec2(length(p.xz), p.y)) - b.xy;
  return min(max(d.x, d.y), 0.0) + length(max(d, 0.0));
}
float sdOpenBox(vec3 p, vec4 b) {  // walls and floor outside the cavity, open at +y
  vec3 e = b.xyz;
  float t = b.w;
  float outer = sdBox(p - vec3(0.0, -0.5 * t, 0.0), vec3(e.x + t, e.y + 0.5 * t, e.z + t));
  float cavity = sdBox(p - vec3(0.0, e.y + t, 0.0), vec3(e.x, 2.0 * e.y + t, e.z));
  return max(outer, -cavity);
}
float sdBowl(vec3 p, vec4 b) {  // hemispherical shell opening to +y
  float m = b.x + 0.5 * b.w;
  vec2 q = vec2(length(p.xz), p.y);
  return (q.y > 0.0 ? length(q - vec2(m, 0.0)) : abs(length(q) - m)) - 0.5 * b.w;
}
float sdTank(vec3 p, vec4 b) { return max(sdBox(p, b.xyz + b.w), -sdBox(p, b.xyz)); }  // closed

#if (EDDY_BODIES & 256) != 0
// A mesh: its lattice sampled trilinearly inside the lattice's box (samplers index only by constants in GLSL
// 3.30, hence the chain). Outside the box, with q the nearest point of the box and d its value (positive: the
// lattice reaches a few cells beyond the mesh), sqrt(|p - q|^2 + d^2): no point of the mesh is nearer, since
// p - q points away from the box along each axis it is clamped on, so a step never passes the surface. (The
// simulation's |p - q| + d is continuous in its gradient but may over-estimate; they agree on the box.)
float meshSample(int slot, vec3 q) {
  vec3 tc = q * uMeshTexScale[slot].xyz + uMeshTexOffset[slot].xyz;
#if EDDY_MESHES > 1
  if (slot == 1) return texture(uMeshSdf1, tc).r;
#endif
#if EDDY_MESHES > 2
  if (slot == 2) return texture(uMeshSdf2, tc).r;
#endif
#if EDDY_MESHES > 3
  if (slot == 3) return texture(uMeshSdf3, tc).r;
#endif
  return texture(uMeshSdf0, tc).r;
}
float sdMesh(vec3 p, vec4 b) {
  int slot = int(b.w);
  vec3 q = clamp(p, uMeshLo[slot].xyz, uMeshHi[slot].xyz), e = p - q;
  float d = meshSample(slot, q), l2 = dot(e, e);
  return l2 > 0.0 ? sqrt(l2 + d * d) : d;
}
#endif

vec3 bodyLocal(int i, vec3 x) { return uBodyR[i] * (x - uBodyA[i].xyz); }

// Body i's distance (only the shapes present are compiled).
float bodyDistance(int i, vec3 x) {
  vec3 p = bodyLocal(i, x);
  vec4 b = uBodyB[i];
  int shape = int(uBodyA[i].w);
  float d = 1e30;
#if (EDDY_BODIES & 2) != 0
  if (shape == 1) d = sdSphere(p, b);
#endif
#if (EDDY_BODIES & 4) != 0
  if (shape == 2) d = sdBox(p, b.xyz);
#endif
#if (EDDY_BODIES & 8) != 0
  if (shape == 3) d = sdCapsule(p, b);
#endif
#if (EDDY_BODIES & 16) != 0
  if (shape == 4) d = sdCylinder(p, b);
#endif
#if (EDDY_BODIES & 32) != 0
  if (shape == 5) d = sdOpenBox(p, b);
#endif
#if (EDDY_BODIES & 64) != 0
  if (shape == 6) d = sdBowl(p, b);
#endif
#if (EDDY_BODIES & 128) != 0
  if (shape == 7) d = sdTank(p, b);
#endif
#if (EDDY_BODIES & 256) != 0
  if (shape == 8) d = sdMesh(p, b);
#endif
  return d;
}

// The nearest body's distance at x and its index. (One loop over the bodies with every present shape's branch
// measured faster on llvmpipe than a loop per shape over bodies sorted by shape.)
float bodiesDistance(vec3 x, out int index) {
  float best = 1e30;
  index = -1;
  for (int i = 0; i < uBodyCount; ++i) {
    float d = bodyDistance(i, x);
    if (d < best) best = d, index = i;
  }
  return best;
}

// Ray parameter span [near, far] (near >= 0) over the bodies' bounding spheres: outside it no body lies, so a
// ray that misses them all marches zero steps. Empty when near > far.
vec2 bodySpan(vec3 ro, vec3 rd) {
  float near = 1e30, far = -1.0;
  for (int i = 0; i < uBodyCount; ++i) {
    vec3 oc = ro - uBodyA[i].xyz;
    float r = uBodyC[i].w, b = dot(oc, rd), disc = b * b - (dot(oc, oc) - r * r);
    if (disc > 0.0) {
      float s = sqrt(disc);
      near = min(near, -b - s);
      far = max(far, -b + s);
    }
  }
  return vec2(max(near, 0.0), far);
}

// Sphere tracing of the bodies' union (the distances are exact or, for the shells, bounds: a step never
// passes a surface) up to tMax; a hit within a tenth of a pixel's footprint. Returns the ray parameter and the
// body, or kNoHit.
float traceBodies(vec3 ro, vec3 rd, float tMax, out int index) {
  index = -1;
  vec2 span = bodySpan(ro, rd);
  float t = span.x, far = min(span.y, tMax);
  for (int s = 0; s < 160 && t <= far; ++s) {
    int i;
    float d = bodiesDistance(ro + rd * t, i);
    if (d < max(1e-5, 0.1 * uPixelAngle * t)) {
      index = i;
      return t;
    }
    t += d;
  }
  return kNoHit;
}

// traceBodies up to the ground: what lies below it is hidden.
float traceBodiesAboveGround(vec3 ro, vec3 rd, out int index) {
  float tGround;
  return traceBodies(ro, rd, groundHit(ro, rd, tGround) ? tGround : 1e30, index);
}

// Soft shadow of the bodies towards the sun from p (penumbra from the closest approach along the ray).
float bodyShadow(vec3 p) {
  vec2 span = bodySpan(p, uSunDir);
  float res = 1.0, t = max(span.x, 1e-4);
  for (int s = 0; s < 64 && t <= span.y; ++s) {
    int i;
    float d = bodiesDistance(p + uSunDir * t, i);
    if (d < 1e-5) return 0.0;
    res = min(res, 16.0 * d / t);
    t += max(d, 1e-4);
  }
  return clamp(res, 0.0, 1.0);
}

vec3 bodyNormal(int i, vec3 p) {
  // Tetrahedral central differences of the one body that was hit (4 evaluations).
  const vec2 k = vec2(1.0, -1.0);
  float h = 1e-4 * max(1.0, length(p - uEye));
#if (EDDY_BODIES & 256) != 0
  // A lattice's trilinear distance has a gradient constant within a cell along each axis: half a cell's step
  // averages it over neighbouring cells, so the shading does not show the lattice.
  if (int(uBodyA[i].w) == 8) h = max(h, 0.5 * uMeshLo[int(uBodyB[i].w)].w);
#endif
  vec3 g = k.xyy * bodyDistance(i, p + k.xyy * h) + k.yyx * bodyDistance(i, p + k.yyx * h) +
           k.yxy * bodyDistance(i, p + k.yxy * h) + k.xxx * bodyDistance(i, p + k.xxx * h);
  return safeNormalize(g, uSunDir);
}
#endif

float pow8(float x) {  // pow() is exp2(log2()) on llvmpipe: squaring is far cheaper
  x *= x;
  x *= x;
  return x * x;
}

vec3 sky(vec3 rd) {
  float h = clamp(rd.y, 0.0, 1.0);
  vec3 c = mix(uSkyHorizon, uSkyZenith, sqrt(h));
  float s = max(dot(rd, uSunDir), 0.0);
  c += uSunColor * (4.0 * smoothstep(0.9995, 0.9998, s) + 0.06 * pow8(s) * pow8(s) * pow8(s));  // disc + glow
  return c;
}

vec3 ambientLight() { return 0.5 * (uSkyHorizon + uSkyZenith) * 0.6; }

// Soft shadow of the liquid towards the sun (penumbra from the closest approach along the ray).
float softShadow(vec3 p) {
  if (!uHasSurface) return 1.0;
  vec2 range = gridInterval(p, uSunDir);
  if (range.x > range.y) return 1.0;
  float res = 1.0, t = range.x;
  for (int i = 0; i < uShadowSteps && t <= range.y; ++i) {
    float d = min(sdf(p + uSunDir * t), uMaxStep);
    if (d < uHitEpsilon) return 0.0;
    res = min(res, 8.0 * d / max(t, 1e-4));
    t += max(d * uStepScale, 0.5 * uSpacing);  // a shadow may miss a sliver; a minimum step bounds its cost
  }
  return clamp(res, 0.0, 1.0);
}

// `spread` widens the pixel footprint for rays bent by the curved liquid surface, whose beams diverge faster.
// bodyShadows: the bodies' shadow too (with EDDY_BODIES; not for reflections, to save their march).
vec3 ground(vec3 p, float t, float grazing, float spread, bool withShadow, bool bodyShadows) {
  vec2 cell = floor(p.xz / uCheckerSize);
  vec3 base = mod(cell.x + cell.y, 2.0) < 0.5 ? uGroundA : uGroundB;
  // Far or grazing squares shrink below a pixel: fade to their mean instead of aliasing.
  float footprint = t * spread * uPixelAngle / sqrt(max(grazing, 0.02));
  float blur = smoothstep(0.25, 1.0, footprint / uCheckerSize);
  base = mix(base, 0.5 * (uGroundA + uGroundB), blur);
  vec3 sun = uSunColor * max(uSunDir.y, 0.0) / kPi;
  if (withShadow) {
    float lit = softShadow(p);
    // Light through the liquid arrives tinted rather than blocked (no caustics).
    vec3 through = EDDY_REFRACTION != 0 ? 0.5 * uLiquidColor : vec3(0.0);
    sun *= mix(through, vec3(1.0), lit);
  }
#if EDDY_BODIES
  if (bodyShadows) sun *= bodyShadow(p);
#endif
  vec3 c = base * (sun + ambientLight());
  return mix(c, uSkyHorizon, 1.0 - exp(-0.015 * t));  // aerial perspective hides the plane's far edge
}

vec3 environment(vec3 ro, vec3 rd, float spread, bool withShadow, bool bodyShadows) {
  float t;
  return groundHit(ro, rd, t) ? ground(ro + rd * t, t, -rd.y, spread, withShadow, bodyShadows) : sky(rd);
}

#if EDDY_BODIES
// An opaque body hit at ray parameter t: its albedo lit by the sun (Lambert, shadowed by the bodies and, with
// withShadow, by the liquid as the ground is), the sky's ambient term, and a faint Blinn-Phong highlight (a
// dielectric's 4% at normal incidence); aerial perspective as on the ground.
vec3 shadeBody(int i, vec3 ro, vec3 rd, float t, bool withShadow) {
  vec3 p = ro + rd * t;
  vec3 n = bodyNormal(i, p);
  if (dot(n, rd) > 0.0) n = -n;  // a ray that starts inside a body sees its inside
  vec3 albedo = uBodyC[i].rgb;
  float cosSun = max(dot(n, uSunDir), 0.0);
  vec3 sun = uSunColor * cosSun;
  if (cosSun > 0.0) {
    sun *= bodyShadow(p + n * max(1e-3, uPixelAngle * t));
    if (withShadow) {
      vec3 through = EDDY_REFRACTION != 0 ? 0.5 * uLiquidColor : vec3(0.0);
      sun *= mix(through, vec3(1.0), softShadow(p));
    }
  }
  vec3 h = normalize(uSunDir - rd);
  const float kShine = 48.0;
  float lobe = (kShine + 8.0) / (8.0 * kPi) * pow(max(dot(n, h), 0.0), kShine);
  vec3 c = albedo * (sun / kPi + ambientLight()) + 0.04 * lobe * sun;
  return mix(c, uSkyHorizon, 1.0 - exp(-0.015 * t));
}
#endif

// What a ray from ro along rd sees past the liquid: the body it meets first (tBody, body: from traceBodies,
// with EDDY_BODIES), else the ground or the sky.
vec3 background(vec3 ro, vec3 rd, float spread, bool withShadow, float tBody, int body) {
#if EDDY_BODIES
  if (tBody >= 0.0) return shadeBody(body, ro, rd, tBody, withShadow);
#endif
  return environment(ro, rd, spread, withShadow, true);
}

float schlick(float cosTheta) {
  float f0 = (uIor - 1.0) / (uIor + 1.0);
  f0 *= f0;
  float m = 1.0 - clamp(cosTheta, 0.0, 1.0), m2 = m * m;
  return f0 + (1.0 - f0) * m2 * m2 * m;
}

// The refracted ray through the liquid: a second march from the entry point `p` to where the ray leaves, which
// sets the ray that carries the transmitted light onwards and its Beer-Lambert transmittance over the path inside.
void refractThrough(vec3 p, vec3 rd, vec3 n, out vec3 exitP, out vec3 exitDir, out vec3 transmittance) {
  vec3 dir = refract(rd, n, 1.0 / uIor);
  // The exit point is seen only blurred through refraction: a looser threshold saves the slow final approach.
  float exitEpsilon = max(uHitEpsilon, 0.2 * uSpacing);
  // Start on the refracted ray itself, deeper than the exit threshold (or the march ends at once); moving off it
  // (e.g. along -n) would shift the whole transmitted image.
  vec3 q = p + dir * (2.0 * exitEpsilon / max(-dot(dir, n), 0.25));
  vec2 range = gridInterval(q, dir);
  float tStop = range.y;
#if EDDY_BODIES
  // A body inside the liquid, met before the ray leaves it, ends the refracted ray there: the ray goes on
  // unbent from that point, and the through ray's body trace finds the body at once.
  int body;
  float tBody = traceBodies(q, dir, range.y, body);
  if (tBody >= 0.0) tStop = tBody;
#endif
  float t = 0.0, d = 0.0;
  for (int i = 0; i < uMaxInsideSteps; ++i) {
    d = -sdf(q + dir * t);  // distance to the surface from inside
    if (d < exitEpsilon || t > tStop) break;
    t += min(d, uMaxStep) * uStepScale;
  }
#if EDDY_BODIES
  if (tBody >= 0.0 && t + max(d, 0.0) >= tBody) {
    exitP = q + dir * tBody;
    exitDir = dir;
    transmittance = exp2(-uSigma * tBody);
    return;
  }
#endif
  // The loose threshold stops up to exitEpsilon short of the surface: the last sampled distance closes the gap
  // at no extra fetch (a 0.2-cell exit error moved a ball lens's image by ~2 px).
  t = min(t + max(d, 0.0), range.y);
  // Seen only through refraction: the one-fetch trilinear gradient is enough here.
  vec3 nOut = safeNormalize(gradLinear(q + dir * t), dir);
  exitP = q + dir * t + nOut * (2.0 * uHitEpsilon);
  exitDir = refract(dir, -nOut, uIor);
  if (dot(exitDir, exitDir) < 1e-6) exitDir = reflect(dir, -nOut);  // total internal reflection: leave anyway
  transmittance = exp2(-uSigma * t);
}

#if EDDY_SMOKE || EDDY_FIRE
// Single-scattering volume march from ro along rd up to tEnd (the liquid's surface, the ground, or far), front to
// back: returns the radiance the volume adds plus its transmittance times `behind`, the radiance arriving from
// beyond tEnd. The interval inside the volume box is cut into equal steps of about uVolStep (at most
// uVolMaxSteps, longer ones then), each sampled at its midpoint, so a uniform medium integrates exactly. Per step
// of length dt with sigma = uSmokeExtinction * smoke: transmittance exp(-sigma dt) (Beer-Lambert); in-scattered
// radiance albedo * (sun * phase * sunTransmittance + ambient) weighted by (1 - exp(-sigma dt)); emission e
// (radiance per unit length) weighted by (1 - exp(-sigma dt)) / sigma, its own attenuation within the step.
vec3 marchVolume(vec3 ro, vec3 rd, float tEnd, vec3 behind) {
  vec3 safeRd = mix(rd, vec3(1e-9), lessThan(abs(rd), vec3(1e-9)));
  vec3 inv = 1.0 / safeRd;
  vec3 t0 = (uVolMin - ro) * inv, t1 = (uVolMax - ro) * inv;
  vec3 tn = min(t0, t1), tf = max(t0, t1);
  float near = max(max(tn.x, tn.y), max(tn.z, 0.0)), far = min(min(min(tf.x, tf.y), tf.z), tEnd);
  int n = far > near ? min(int(ceil((far - near) / uVolStep)), uVolMaxSteps) : 0;
  float dt = (far - near) / float(max(n, 1));
  vec3 radiance = vec3(0.0);
  float transmittance = 1.0;
  // Sample positions move by a fixed texture-space step: one add per step instead of a world-to-texture map.
  vec3 first = ro + rd * (near + 0.5 * dt), advance = rd * dt;
#if EDDY_SMOKE
  // Henyey-Greenstein phase of light from the sun scattered towards the eye (cos = dot(rd, sun)): per pixel, as
  // are the source's two parts, J = sunPart * sunTransmittance + ambientPart.
  float g = uPhaseG, cosTheta = dot(rd, uSunDir), denom = 1.0 + g * g - 2.0 * g * cosTheta;
  vec3 sunPart = uSmokeAlbedo * uSunColor * ((1.0 - g * g) / (4.0 * kPi * denom * sqrt(denom)));
  vec3 ambientPart = uSmokeAlbedo * ambientLight();
  vec3 smokeTc = first * uSmokeScale + uSmokeOffset, smokeStep = advance * uSmokeScale;
  float opticalStep = -uSmokeExtinction * dt * 1.44269504;  // exp(-sigma dt) = exp2(smoke * opticalStep)
#endif
#if EDDY_FIRE
  vec3 tc = first * uVolTexScale + uVolTexOffset, tcStep = advance * uVolTexScale;
#endif
  for (int i = 0; i < n; ++i) {
    float stepT = 1.0, sigma = 0.0;
#if EDDY_SMOKE
    vec2 smoke = texture(uSmoke, smokeTc).rg;
    smokeTc += smokeStep;
    stepT = exp2(smoke.r * opticalStep);
    sigma = uSmokeExtinction * smoke.r;
    radiance += (transmittance * (1.0 - stepT)) * (sunPart * smoke.g + ambientPart);
#endif
#if EDDY_FIRE
    float kelvin = uAmbientTemperature + texture(uTemperature, tc).r;
    float excess = (kelvin - uFireVisible) * uFireInvScale;
    float glow = excess > 0.0 ? uFireIntensity * pow(excess, uFireExponent) : 0.0;
#if EDDY_FLAME
    glow *= (1.0 - uFlameWeight) + uFlameWeight * clamp(texture(uFlame, tc).r * uFlameInvReference, 0.0, 1.0);
#endif
    tc += tcStep;
    vec3 color = texture(uBlackbody, uBlackbodyMap.x - uBlackbodyMap.y / max(kelvin, 1.0)).rgb;
    float path = sigma * dt > 1e-3 ? (1.0 - stepT) / sigma : dt * (1.0 - 0.5 * sigma * dt);
    radiance += (transmittance * glow * path) * color;
#endif
    transmittance *= stepT;
    if (transmittance < 1e-4) break;  // nothing behind shows any more
  }
  return radiance + transmittance * behind;
}
#endif

vec3 heat(float x) {  // blue -> green -> red
  x = clamp(x, 0.0, 1.0);
  return clamp(vec3(2.0 * x - 0.5, 1.0 - abs(2.0 * x - 1.0) * 1.5 + 0.5, 1.5 - 2.0 * x), 0.0, 1.0);
}

vec3 toneMap(vec3 c) {
  c = max(c * uExposure, vec3(0.0));
  c = (c * (2.51 * c + 0.03)) / (c * (2.43 * c + 0.59) + 0.14);  // ACES fit (Narkowicz)
  return sqrt(clamp(c, 0.0, 1.0));  // gamma 2 is close to sRGB and much cheaper than pow on llvmpipe
}

void main() {
  vec2 ndc = gl_FragCoord.xy / uResolution * 2.0 - 1.0;
  vec3 rd = normalize(uForward + ndc.x * uRight + ndc.y * uUp);

  int steps = 0;
  float tHit = kNoHit;
#if EDDY_BODIES
  // The bodies first: the liquid is traced only up to the nearest one (nearest hit wins).
  int body;
  float tBody = traceBodiesAboveGround(uEye, rd, body);
#endif
  if (uHasSurface) {
    vec2 range = gridInterval(uEye, rd);
#if EDDY_BODIES
    if (tBody >= 0.0) range.y = min(range.y, tBody);
#endif
    if (range.x <= range.y) tHit = traceSurface(uEye, rd, range, uMaxSteps, steps);
  }
  float tGround;
  if (tHit >= 0.0 && groundHit(uEye, rd, tGround) && tGround < tHit) tHit = kNoHit;  // liquid below the ground
  bool hit = tHit >= 0.0;
  // The shaded view is two passes: the background variant over the whole frame and the liquid variant only
  // inside the scissored screen rectangle of the traced box (the scissor culls before shading; discard does not
  // save work on llvmpipe). Fixing `hit` lets the compiler drop the other pass's code entirely.
#if EDDY_PASS == 1
  if (hit) discard;
  hit = false;
#elif EDDY_PASS == 2
  if (!hit) discard;
  hit = true;
#endif
  vec3 p = uEye + rd * max(tHit, 0.0);
#if EDDY_VIEW == 1 || EDDY_VIEW == 3
  vec3 n = -rd;  // not needed by these views
#else
  vec3 n = hit ? sdfNormal(p, -rd) : -rd;
#endif

#if EDDY_VIEW == 1
  fragColor = vec4(vec3(hit ? 1.0 : 0.0), 1.0);
#elif EDDY_VIEW == 2
  fragColor = vec4(hit ? n * 0.5 + 0.5 : vec3(0.0), 1.0);
#elif EDDY_VIEW == 3
  fragColor = vec4(steps == 0 ? vec3(0.0) : heat(float(steps) / float(uMaxSteps)), 1.0);
#else
  {
    // A miss sees the environment along the primary ray; a hit mixes its reflection with the light that comes
    // through the liquid (Schlick Fresnel), plus a diffuse body term and the sun's Blinn-Phong highlight.
    vec3 throughRo = uEye, throughRd = rd, throughWeight = vec3(1.0), surface = vec3(0.0);
    if (hit) {
      vec3 v = -rd;
      float fresnel = schlick(dot(n, v));
      vec3 reflected = environment(p + n * (2.0 * uHitEpsilon), reflect(rd, n), kBentSpread, false, false);
      vec3 body = uLiquidColor * (uSunColor * max(dot(n, uSunDir), 0.0) / kPi + ambientLight());
      vec3 h = normalize(uSunDir + v);
      // Energy-normalised Blinn-Phong lobe, weighted by Fresnel at the half vector.
      float lobe = (uShininess + 8.0) / (8.0 * kPi) * pow(max(dot(n, h), 0.0), uShininess);
      vec3 specular = uSunColor * lobe * schlick(dot(h, v)) * step(0.0, dot(n, uSunDir));
#if EDDY_REFRACTION
      vec3 transmittance;
      refractThrough(p, rd, n, throughRo, throughRd, transmittance);
      throughWeight = (1.0 - fresnel) * transmittance;
      body *= uDiffuse;
#else
      throughWeight = vec3(0.0);
#endif
      surface = (1.0 - fresnel) * body + fresnel * reflected + specular;
    }
#if EDDY_BODIES
    // Past the liquid, the refracted ray meets the bodies too (a miss already traced them along rd; without
    // refraction nothing comes through).
#if EDDY_REFRACTION
    if (hit) tBody = traceBodiesAboveGround(throughRo, throughRd, body);
#else
    if (hit) tBody = kNoHit;
#endif
    vec3 c = surface + throughWeight * background(throughRo, throughRd, hit ? kBentSpread : 1.0,
                                                  !hit && EDDY_GROUND_SHADOW != 0, tBody, body);
#else
    vec3 c = surface + throughWeight * environment(throughRo, throughRd, hit ? kBentSpread : 1.0,
                                                   !hit && EDDY_GROUND_SHADOW != 0, true);
#endif
#if EDDY_SMOKE || EDDY_FIRE
    // The volume in front of what the ray meets: the liquid's surface, else a body, else the ground, else the
    // sky.
    float tEnd = hit ? tHit : (groundHit(uEye, rd, tGround) ? tGround : 1e30);
#if EDDY_BODIES
    if (!hit && tBody >= 0.0) tEnd = tBody;
#endif
    c = marchVolume(uEye, rd, tEnd, c);
#endif
    fragColor = vec4(toneMap(c), 1.0);
  }
#endif
}
