// The scene's bodies in the flow: no-through on every body surface, particles kept out of the solids, and the
// bodies' motion.
//
// No-through (u . n = U_body . n on each surface) by the method of fundamental solutions (Fairweather &
// Karageorghis 1998): a potential flow grad(phi) of point sources placed inside each solid, a little below
// its surface, is added to the vortons' Biot-Savart field. Its strengths are the weighted least-squares fit
// of the normal velocity the vortons, the free stream and the body's own motion leave on collocation points
// about one panel spacing apart on the surface, with the net flux held at zero (the solid keeps its
// volume). The fit's pseudo-inverse depends only on the shape, so it is factored once in the body's frame;
// each evaluation costs one extra solve of the vortons' field at the collocation points, a matrix-vector
// product per body, and a direct sum of the sources at the targets. The sources lie inside the solid, so the
// added field is smooth in the fluid, right up to the surface. Several bodies, and the plane's images of
// the sources, are coupled by block Gauss-Seidel sweeps. The walls are free-slip: no vorticity is made at
// them.
//
// The same fit gives each body's added-mass tensor (M_jk = -rho0 \oint phi_k n_j dA for unit translations),
// with which a dynamic body's translation is integrated implicitly (stable for bodies lighter than the
// fluid), under gravity and the buoyancy of the fluid's density field integrated over the body. Its rotation
// follows Euler's equations about its centroid (the angular momentum I w is advanced by the buoyancy's and
// the contacts' torques, then w = I^-1 L in the new orientation, so a free body keeps L exactly).
//
// The flow the vortons make moves a dynamic body by the inviscid force of an accelerating, non-uniform
// stream on a body small against the flow's scale (Auton, Hunt & Prud'homme 1988; the inviscid part of
// Maxey & Riley 1983): F = (rho0 V + M_a) Du/Dt, Du/Dt the fluid's acceleration at the centroid without
// the body. So a neutrally buoyant body moves as a fluid particle, a light one is drawn into a vortex's
// low-pressure core and a heavy one is flung out. The walls are free-slip, so the fluid makes no drag of
// its own; with BodyMotionSettings::drag a dynamic body takes the standard drag curve's force against its
// velocity relative to that flow, integrated implicitly (a light body's response time can be shorter than
// a step). That drag's momentum is not given back to the fluid (the wake it stands for is not made). The
// fluid's added inertia to rotation and the torque of the flow are not modelled.
#pragma once

#include <cstdint>
#include <optional>
#include <span>
#include <vector>

#include <glm/mat3x3.hpp>
#include <glm/vec3.hpp>

#include "engine/uniform_grid.h"
#include "sim/bodies/bodies.h"

namespace eddy {

// The fundamental-solution fit of one body, in its own frame.
struct BodyBoundary {
  std::vector<SurfaceSample> collocation;
  std::vector<glm::vec3> sources;  // inside the solid
  float regularization = 0.0f;     // the source kernel's core (m), a twentieth of the source spacing
  // The least-squares pseudo-inverse, sources x collocation, row-major: q = P b for normal velocities b.
  std::vector<double> pseudoInverse;
  // The far field: equivalent sources on a sphere about the origin, fitted so that their potential matches
  // the sources' on a check sphere twice the body's reach (the kernel-independent FMM's upward equivalent
  // density, Ying, Biros & Zorin 2004). Targets beyond farRadius see them instead of every source.
  std::vector<glm::vec3> equivalent;
  std::vector<double> equivalentMap;  // equivalent x sources, row-major
  float farRadius = 0.0f;
  glm::mat3 addedMass{
      0.0f};  // per unit fluid density (m^3), body frame, in free space (used for dynamic bodies)
  std::vector<glm::vec3> interior;  // lattice points inside the solid
  double interiorWeight = 0.0;      // volume each interior point stands for (m^3)

  // Samples the surface at `spacing`, places the sources, factors the fit. With `mirror` (the plane in the
  // body's frame, for a static body beside the scene's plane) each source comes with its image, so the fit
  // holds the plane's coupling exactly. Throws InputError when the shape yields too few surface samples at
  // that spacing.
  void build(const ShapeGeometry& shape, float spacing, const std::string& name,
             const Plane* mirror = nullptr);
  bool imaged = false;   // the fit includes the sources' images in the plane
  float spacing = 0.0f;  // of the collocation points (m)
  std::size_t collocationCount() const { return collocation.size(); }
  void buildFarField();
  // q (sources) for normal-velocity deficits b (collocation).
  void fit(std::span<const double> b, std::span<double> q) const;
};

// A force on a dynamic body from a fluid that the body system does not model itself (a liquid's pressure
// integrated over the body's surface), and the extra inertia that keeps an explicit coupling to it stable.
struct BodyLoad {
  glm::vec3 force{0.0f};   // N
  glm::vec3 torque{0.0f};  // N m, about the body's centroid
  // kg: added to the body's mass (and its inertia scaled alike) on the left-hand side. An explicit force
  // lags the fluid's own added-mass reaction by a step, which is unstable for a body lighter than the
  // fluid it moves unless the step treats at least that much inertia as the body's.
  float extraMass = 0.0f;
};

struct BodyMotionSettings {
  glm::vec3 gravity{0.0f, -9.81f, 0.0f};
  double ambientDensity = 1000.0;
  // The drag of the boundary layer and wake the free-slip fluid does not resolve: the standard drag curve
  // of the body's volume-equivalent sphere (Schiller & Naumann 1933), at Reynolds numbers of this
  // kinematic viscosity (m^2/s).
  bool drag = false;
  double dragViscosity = 1e-6;
  // Which bodies a call to advance moves, and, when `loads` is set (one per body), the dynamic bodies' fluid
  // force in place of buoyancy, the flow's push and drag.
  bool moveKinematic = true, moveDynamic = true;
  const std::vector<BodyLoad>* loads = nullptr;
};

// The standard drag curve of a sphere (Schiller & Naumann 1933, as in Clift, Grace & Weber 1978):
// C_D = 24 / Re (1 + 0.15 Re^0.687) up to Re = 1000, 0.44 above (Newton's regime).
double sphereDragCoefficient(double reynolds);

class BodySystem {
 public:
  // Takes the scene's bodies; builds each body's fit at panel spacing `spacing` (m), coarsened for a body
  // that would need more than maxPoints collocation points (0: no limit).
  void load(SceneBodies scene, float spacing, std::size_t maxPoints = 0);
  bool empty() const { return bodies_.empty(); }
  // Places body i (the demo's drag): its position, orientation and velocity, from now on. A dynamic body
  // goes on from there under its forces.
  void place(std::size_t i, const glm::vec3& position, const glm::quat& orientation,
             const glm::vec3& velocity);
  // Puts the bodies back in the given states (positions, velocities; the shapes are the loaded ones).
  void setStates(const std::vector<Body>& states) {
    bodies_ = states;
    refresh();
  }
  const std::vector<Body>& bodies() const { return bodies_; }
  std::vector<Body>& bodies() { return bodies_; }
  const std::optional<Plane>& plane() const { return plane_; }
  const BodyBoundary& boundary(std::size_t i) const { return boundaries_[i]; }
  float spacing() const { return spacing_; }  // the finest body's panel spacing (m)

  // World positions of every body's collocation points, body by body (valid until the bodies move).
  std::span<const glm::vec3> collocationPoints() const { return collocation_; }
  // Fits the sources to `u` (the vortons' field, with the plane's images, at collocationPoints()) and the
  // uniform `freeStream`: afterwards the sum of all three has no normal velocity relative to each body.
  void solve(std::span<const glm::vec3> u, const glm::vec3& freeStream);
  // Adds the fitted sources' velocity (and its gradient, when `gradient` is not empty) at `at`.
  void addVelocity(std::span<const glm::vec3> at, std::span<glm::vec3> velocity,
                   std::span<glm::mat3> gradient = {}) const;
  // Moves every point closer than its margin to a body's surface onto that distance along the normal;
  // returns how many moved. Point i's margin is scale * radii[i], or `scale` when radii is empty.
  std::size_t pushOut(std::span<glm::vec3> points, float scale, std::span<const float> radii = {}) const;
  // Advances kinematic and dynamic bodies over dt, to time t (s; a keyframed body takes its pose at t);
  // `density` is the fluid's splatted density excess.
  void advance(double dt, const BodyMotionSettings& s, const UniformGrid<float>& density, double t = 0.0);
  // The centroids of the dynamic bodies, in body order: where the velocity stage samples the flow they sit
  // in (Body::flow).
  std::vector<glm::vec3> flowPoints() const;
  // Takes that flow at flowPoints() at time t (u with the free stream, grad u). A sample at the time of the
  // last one replaces it (the same state rebuilt); a later one moves it to Body::flowBefore.
  void sampleFlow(double t, std::span<const glm::vec3> u, std::span<const glm::mat3> gradient);
  // The fluid's acceleration Du/Dt at body i's centroid, moving at `centroidVelocity`: the change of the
  // sampled u along the body's path, d/dt = d/dt|x + V . grad, plus (u - V) . grad u. Zero until two
  // samples exist.
  glm::vec3 flowAcceleration(std::size_t i, const glm::vec3& centroidVelocity) const;
  // Largest speed of any body's surface (m/s), for the time-step cap.
  float maxSurfaceSpeed() const;
  // The fluid's buoyancy on body i: -g times the fluid mass its volume displaces (N); with `torque`, also its
  // moment about world point `about` (N m), which a density field that varies across the body makes.
  glm::vec3 buoyancy(std::size_t i, const BodyMotionSettings& s, const UniformGrid<float>& density,
                     glm::vec3* torque = nullptr, const glm::vec3& about = glm::vec3(0.0f)) const;
  // Body i's mass properties at its density: the inertia tensor about its centroid in the world frame
  // (kg m^2) and the centroid's world position (m).
  glm::mat3 inertia(std::size_t i) const;
  glm::vec3 centroid(std::size_t i) const;
  // Body i's added-mass tensor in the world frame (kg).
  glm::mat3 addedMass(std::size_t i, double ambientDensity) const;
  std::vector<BodyView> views() const;

 private:
  void refresh();  // world-frame collocation points after the bodies moved
  void contact(double ambientDensity, float dt, float gravity);  // non-penetration with restitution: dynamic
                                                                 // bodies against the plane and other bodies
  void contactPlane(std::size_t i, double ambientDensity, float dt, float gravity);
  struct ContactPoint {
    glm::vec3 x{0.0f}, normal{0.0f};  // world; the normal pushes the body away from its partner
    float gap = 0.0f;                 // m, >= 0
  };
  struct ContactBody;
  ContactBody contactBody(std::size_t i, double ambientDensity) const;
  void storeContactBody(std::size_t i, const ContactBody& s);
  static void solveContacts(ContactBody& a, ContactBody& b, const std::vector<ContactPoint>& points, float dt,
                            float resting, float restitution, float mu);
  std::optional<Plane> plane_;
  std::vector<Body> bodies_;
  std::vector<BodyBoundary> boundaries_;
  std::vector<ShapeGeometry::MassProperties> massProperties_;  // per body, unit density, body frame
  float spacing_ = 0.0f;
  std::vector<glm::vec3> collocation_, collocationNormal_;
  std::vector<std::size_t> collocationStart_;  // body b's points are [start[b], start[b+1])
  // The sources of the last solve in the world frame, one cluster per body and one per body's image in the
  // plane, structure-of-arrays for the summation loops.
  struct Cluster {
    glm::vec3 center{0.0f};
    float far2 = 0.0f;  // squared distance beyond which the equivalent sources stand in
    std::size_t begin = 0, end = 0, equivalentBegin = 0, equivalentEnd = 0, body = 0;
    bool image = false;
  };
  struct Points {
    std::vector<float> x, y, z, q, core2;  // q: strength / (4 pi)
    void clear();
    void push(const glm::vec3& p, float core2);
    std::size_t size() const { return x.size(); }
  };
  std::vector<Cluster> clusters_;
  std::vector<std::vector<double>> baseScratch_, rhsScratch_;  // solve's right-hand sides, per body
  std::vector<double> previousScratch_;                        // solve's strengths of the last sweep
  Points fine_, equivalent_;
  std::vector<double> strength_;  // the fitted strengths, body by body (the images share them)
  std::vector<std::size_t> strengthStart_;
  void publish(std::size_t body);  // copies body's strengths (and its equivalents') into the clusters
  // Adds the velocity (and gradient) at x of every cluster for which keep(cluster) holds.
  template <typename Keep>
  void accumulate(const glm::vec3& x, glm::vec3& u, glm::mat3* g, Keep keep) const;
};

}  // namespace eddy
