// Picking and dragging bodies: the pure geometry of apps/eddy-demo/body_picking.h (pixel rays, ray-body hits,
// the drag plane, the drag velocity), then the Bodies panel and a Ctrl + drag in the view driven through
// DemoUi with synthetic mouse input (an ImGui context without a renderer: nothing is drawn).
#include <cmath>
#include <memory>
#include <vector>

#include <glm/geometric.hpp>
#include <gtest/gtest.h>
#include <imgui.h>

#include "apps/eddy-demo/body_picking.h"
#include "apps/eddy-demo/demo_ui.h"
#include "apps/eddy-demo/simulation_thread.h"
#include "render/camera_math.h"
#include "render/offscreen_renderer.h"
#include "render/render_settings.h"
#include "tests/demo/test_support.h"

namespace eddy {
namespace {

constexpr float kPi = 3.14159265f;
const glm::vec2 kViewport(640.0f, 480.0f);

Camera lookAt(const glm::vec3& eye, const glm::vec3& target, const glm::vec3& up = {0, 1, 0}) {
  Camera c;
  c.eye = eye;
  c.target = target;
  c.up = up;
  c.fovYDegrees = 45.0f;
  return c;
}

BodyView sphere(const glm::vec3& at, float radius) {
  BodyView b;
  b.shape = BodyShape::Sphere;
  b.position = at;
  b.size = glm::vec3(radius);
  return b;
}

TEST(BodyPicking, CentrePixelPicksTheSphereAndASidePixelNothing) {
  const Camera cam = lookAt({0, 0, 3}, {0, 0, 0});
  const std::vector<BodyView> bodies = {sphere({0, 0, 0}, 0.2f)};
  const Ray centre = pixelRay(cam, kViewport * 0.5f, kViewport);
  EXPECT_NEAR(glm::length(centre.direction - glm::vec3(0, 0, -1)), 0.0f, 1e-6f);
  EXPECT_EQ(pickBody(centre, bodies), 0);
  const std::optional<float> t = rayBody(centre, bodies[0]);
  ASSERT_TRUE(t);
  EXPECT_NEAR(*t, 2.8f, 1e-3f);  // the sphere's front, not its bounding sphere's (the same here) or centre
  // 0.2 m at 3 m depth spans 0.2 / (3 tan 22.5deg) * 240 = 38.6 px: 60 px to the side misses, 30 hits.
  EXPECT_EQ(pickBody(pixelRay(cam, kViewport * 0.5f + glm::vec2(60, 0), kViewport), bodies), -1);
  EXPECT_EQ(pickBody(pixelRay(cam, kViewport * 0.5f + glm::vec2(0, 30), kViewport), bodies), 0);
  EXPECT_EQ(pickBody(pixelRay(cam, {10, 240}, kViewport), bodies), -1);
  EXPECT_EQ(pickBody(centre, std::vector<BodyView>{}), -1);
}

TEST(BodyPicking, NearestHitWinsAndBehindTheEyeDoesNot) {
  const Camera cam = lookAt({0, 0, 3}, {0, 0, 0});
  // Listed far one first: the near one (index 1) is what the mouse is on.
  const std::vector<BodyView> bodies = {sphere({0, 0, -1}, 0.3f), sphere({0, 0, 1}, 0.1f),
                                        sphere({0, 0, 5}, 0.5f)};  // behind the eye
  EXPECT_EQ(pickBody(pixelRay(cam, kViewport * 0.5f, kViewport), bodies), 1);
  // An off-centre body, found at the pixel it projects to (projectToPixel is pixelRay's inverse).
  const std::vector<BodyView> side = {sphere({0.5f, 0.3f, -0.4f}, 0.05f)};
  const std::optional<glm::vec2> px = projectToPixel(cam, side[0].position, kViewport);
  ASSERT_TRUE(px);
  EXPECT_GT(px->x, 320.0f);  // right of centre
  EXPECT_LT(px->y, 240.0f);  // above it (window y points down)
  EXPECT_EQ(pickBody(pixelRay(cam, *px, kViewport), side), 0);
  const Ray r = pixelRay(cam, *px, kViewport);
  const glm::vec3 toBody = side[0].position - r.origin;
  EXPECT_NEAR(glm::length(glm::cross(toBody, r.direction)), 0.0f, 1e-5f);  // the ray passes through it
}

TEST(BodyPicking, PickedPixelIsWhereTheRendererDrawsTheBody) {
  // The pick's pixel convention against the raymarcher's picture (rows top first, as the window's mouse):
  // a red ball off to the upper right is red at the pixel projectToPixel gives, and not beside it.
  std::unique_ptr<OffscreenRenderer> renderer;
  try {
    renderer = OffscreenRenderer::create(320, 180);
  } catch (const GlUnavailableError& e) {
    GTEST_SKIP() << "no offscreen renderer: " << e.what();
  }
  const Camera cam = lookAt({0, 0.2f, 3}, {0, 0, 0});
  BodyView ball = sphere({0.6f, 0.3f, 0.0f}, 0.12f);
  ball.color = glm::vec3(0.9f, 0.05f, 0.05f);
  const std::vector<BodyView> bodies = {ball};
  FrameView view;
  view.bodies = bodies;
  RenderSettings settings;
  settings.width = 320;
  settings.height = 180;
  const Image picture = renderer->render(view, cam, settings);
  const glm::vec2 viewport(320.0f, 180.0f);
  auto red = [&](const glm::vec2& px) {
    const std::uint8_t* p = picture.pixel(int(px.x), int(px.y));
    return p[0] > 2 * std::max(p[1], p[2]) + 10;
  };
  glm::vec3 forward, right, up;
  cameraBasis(cam, forward, right, up);
  const std::optional<glm::vec2> centre = projectToPixel(cam, ball.position, viewport);
  const std::optional<glm::vec2> beside = projectToPixel(cam, ball.position - 0.3f * up, viewport);
  ASSERT_TRUE(centre && beside);
  EXPECT_TRUE(red(*centre));
  EXPECT_FALSE(red(*beside));
  EXPECT_EQ(pickBody(pixelRay(cam, *centre + 0.5f, viewport), bodies), 0);  // the pixel's centre
  EXPECT_EQ(pickBody(pixelRay(cam, *beside + 0.5f, viewport), bodies), -1);
}

TEST(BodyPicking, RayPassesThroughABowlsOpeningToItsFloor) {
  // Looking straight down into a bowl (inner radius 0.3, opening at +y): the bounding sphere starts 0.32 m
  // above the centre, the solid only at the inner floor, 0.3 m below it.
  BodyView bowl;
  bowl.shape = BodyShape::Bowl;
  bowl.size = glm::vec3(0.3f);
  bowl.thickness = 0.02f;
  const Camera cam = lookAt({0, 3, 0}, {0, 0, 0}, {0, 0, -1});
  const std::optional<float> t = rayBody(pixelRay(cam, kViewport * 0.5f, kViewport), bowl);
  ASSERT_TRUE(t);
  EXPECT_NEAR(*t, 3.3f, 2e-3f);
  // Seen from the side at the height of the opening's centre, the ray runs through the cavity: no hit
  // until the wall on the far side... and the near wall comes first.
  const Camera side = lookAt({3, -0.15f, 0}, {0, -0.15f, 0});
  const std::optional<float> s = rayBody(pixelRay(side, kViewport * 0.5f, kViewport), bowl);
  ASSERT_TRUE(s);
  const float outer = std::sqrt(0.32f * 0.32f - 0.15f * 0.15f);  // the outer wall at y = -0.15
  EXPECT_NEAR(*s, 3.0f - outer, 2e-3f);
  // A plane has no bounding sphere and is never picked.
  BodyView plane;
  plane.shape = BodyShape::Plane;
  EXPECT_FALSE(rayBody(pixelRay(cam, kViewport * 0.5f, kViewport), plane));
}

TEST(BodyPicking, DragPlaneMovesThePickedPointByThePixelsAtItsDepth) {
  for (const Camera& cam : {lookAt({0, 0, 3}, {0, 0, 0}), lookAt({1.5f, 1.0f, 2.0f}, {0, 0.1f, 0})}) {
    const glm::vec3 body(0.1f, -0.2f, 0.5f);
    glm::vec3 forward, right, up;
    cameraBasis(cam, forward, right, up);
    const float depth = glm::dot(body - cam.eye, forward);
    const DragPlane plane = dragPlane(cam, body);
    const std::optional<glm::vec2> px = projectToPixel(cam, body, kViewport);
    ASSERT_TRUE(px);
    const std::optional<glm::vec3> start = intersect(pixelRay(cam, *px, kViewport), plane);
    ASSERT_TRUE(start);
    EXPECT_NEAR(glm::length(*start - body), 0.0f, 1e-5f);
    // One pixel is 2 z tan(fov/2) / height metres at depth z, in x and y alike (square pixels).
    const float metresPerPixel = 2.0f * depth * std::tan(22.5f * kPi / 180.0f) / kViewport.y;
    const float n = 40.0f;
    const std::optional<glm::vec3> moved =
        intersect(pixelRay(cam, *px + glm::vec2(n, -n / 2), kViewport), plane);  // right, and up
    ASSERT_TRUE(moved);
    const glm::vec3 d = *moved - *start;
    EXPECT_NEAR(glm::dot(d, right), n * metresPerPixel, 1e-4f);
    EXPECT_NEAR(glm::dot(d, up), 0.5f * n * metresPerPixel, 1e-4f);
    EXPECT_NEAR(glm::dot(d, forward), 0.0f, 1e-5f);  // the depth stays
  }
  // A ray parallel to the plane, or meeting it behind the eye, gives nothing.
  const Camera cam = lookAt({0, 0, 3}, {0, 0, 0});
  EXPECT_FALSE(intersect(Ray{{0, 0, 3}, {1, 0, 0}}, dragPlane(cam, {0, 0, 0})));
  EXPECT_FALSE(intersect(Ray{{0, 0, 3}, {0, 0, -1}}, dragPlane(cam, {0, 0, 4})));
}

TEST(BodyPicking, DragVelocityIsSmoothedAndClamped) {
  DragVelocity v(20.0f, 0.05f);
  // 1 cm per 1/100 s: 1 m/s, approached exponentially with time constant 0.05 s.
  for (int i = 0; i < 5; ++i) v.update({0.01f, 0, 0}, 0.01f);
  EXPECT_NEAR(v.value().x, 1.0f - std::exp(-1.0f), 1e-4f);  // 0.05 s: one time constant
  for (int i = 0; i < 100; ++i) v.update({0.01f, 0, 0}, 0.01f);
  EXPECT_NEAR(v.value().x, 1.0f, 1e-4f);
  EXPECT_EQ(v.update({5, 0, 0}, 0.0f), v.value());           // no time between events: no estimate
  for (int i = 0; i < 100; ++i) v.update({0, 3, 0}, 0.01f);  // 300 m/s asked for
  EXPECT_NEAR(glm::length(v.value()), 20.0f, 1e-3f);
  for (int i = 0; i < 200; ++i) v.update({0, 0, 0}, 0.01f);  // the mouse stopped
  EXPECT_LT(glm::length(v.value()), 1e-3f);
}

// The small scene with one body beside the drop, its fit on ~90 collocation points (fast to load).
SceneFile sceneWithBall(const char* body) {
  SceneFile scene = test::smallScene();
  scene.parameters["walls.panel_spacing"] = 0.03;
  scene.bodies = nlohmann::json::array({nlohmann::json::parse(body)});
  return scene;
}

// DemoUi with a static ball in the small scene, fed mouse and modifier state by hand.
class BodiesUi : public ::testing::Test {
 protected:
  static constexpr int kWidth = 1280, kHeight = 720;
  void SetUp() override {
    ImGui::CreateContext();
    ImGuiIO& io = ImGui::GetIO();
    io.IniFilename = nullptr;
    io.DisplaySize = ImVec2(float(kWidth), float(kHeight));
    io.DeltaTime = 1.0f / 60.0f;
    unsigned char* pixels = nullptr;
    int w = 0, h = 0;
    io.Fonts->GetTexDataAsRGBA32(&pixels, &w, &h);  // no renderer: the atlas only has to exist
    const SceneFile scene =
        sceneWithBall(R"({"type": "sphere", "name": "ball", "position": [0.4, 0.2, 0.0], "radius": 0.08})");
    sim_ = std::make_unique<SimulationThread>(2);
    sim_->load(scene);
    sim_->waitIdle();
    ui_ = std::make_unique<DemoUi>(*sim_, EDDY_ASSET_DIR);
    frame({-1, -1}, false, false);  // takes the snapshot, lays out the panels
  }
  void TearDown() override {
    ui_.reset();
    sim_.reset();
    ImGui::DestroyContext();
  }
  void frame(const glm::vec2& mouse, bool down, bool ctrl) {
    ImGuiIO& io = ImGui::GetIO();
    io.MousePos = ImVec2(mouse.x, mouse.y);
    io.MouseDown[0] = down;
    io.KeyCtrl = ctrl;
    ImGui::NewFrame();
    ui_->frame(kWidth, kHeight);
    ImGui::Render();
  }
  BodyView worldBall() {
    sim_->waitIdle();
    const auto s = sim_->snapshot();
    EXPECT_EQ(s->frame->bodies.size(), 1u);
    return s->frame->bodies.at(0);
  }
  std::unique_ptr<SimulationThread> sim_;
  std::unique_ptr<DemoUi> ui_;
};

TEST_F(BodiesUi, PanelListsTheBodiesAndAClickSelects) {
  const auto s = sim_->snapshot();
  ASSERT_EQ(s->frame->bodyStates.size(), 1u);
  EXPECT_EQ(s->frame->bodyStates[0].name, "ball");
  EXPECT_EQ(ui_->bodiesPanelRows(), 1);
  EXPECT_EQ(ui_->selectedBody(), -1);
  const glm::vec2 viewport(kWidth, kHeight);
  const std::optional<glm::vec2> px = projectToPixel(ui_->camera(), {0.4f, 0.2f, 0.0f}, viewport);
  ASSERT_TRUE(px);
  frame(*px, false, false);
  frame(*px, true, false);
  frame(*px, false, false);  // released where pressed: a click
  EXPECT_EQ(ui_->selectedBody(), 0);
  frame(*px - glm::vec2(200, 0), false, false);
  frame(*px - glm::vec2(200, 0), true, false);
  frame(*px - glm::vec2(200, 0), false, false);  // a click on nothing
  EXPECT_EQ(ui_->selectedBody(), -1);
}

TEST_F(BodiesUi, CtrlDragMovesTheBodyFacingTheCameraAndReleaseStopsIt) {
  const Camera cam = ui_->camera();
  const glm::vec3 start(0.4f, 0.2f, 0.0f);
  glm::vec3 forward, right, up;
  cameraBasis(cam, forward, right, up);
  const float metresPerPixel =
      2.0f * glm::dot(start - cam.eye, forward) * std::tan(22.5f * kPi / 180.0f) / float(kHeight);
  const std::optional<glm::vec2> px = projectToPixel(cam, start, glm::vec2(kWidth, kHeight));
  ASSERT_TRUE(px);
  // Off the centre by a few pixels: the grab point's offset keeps the body from jumping to the mouse.
  const glm::vec2 grab = *px + glm::vec2(3, 2);
  frame(grab, false, true);
  frame(grab, true, true);
  EXPECT_TRUE(ui_->draggingBody());
  EXPECT_EQ(ui_->selectedBody(), 0);
  for (int i = 1; i <= 4; ++i) frame(grab + glm::vec2(10.0f * float(i), 0), true, true);
  BodyView ball = worldBall();
  EXPECT_NEAR(glm::dot(ball.position - start, right), 40.0f * metresPerPixel, 1e-4f);
  EXPECT_NEAR(glm::length(ball.position - start - glm::dot(ball.position - start, right) * right), 0.0f,
              1e-4f);
  // Mid-drag the fluid sees the motion: 10 px per 1/60 s, smoothed over 0.05 s, along the camera's right.
  const float full = 10.0f * metresPerPixel * 60.0f;
  EXPECT_GT(glm::dot(ball.velocity, right), 0.5f * full);
  EXPECT_LT(glm::length(ball.velocity), full * 1.0001f);
  EXPECT_EQ(ui_->camera().eye, cam.eye);        // Ctrl + left is not an orbit
  frame(grab + glm::vec2(40, 0), false, true);  // released
  EXPECT_FALSE(ui_->draggingBody());
  ball = worldBall();
  EXPECT_EQ(ball.velocity, glm::vec3(0.0f));  // a static body: its own velocity (none) back
  EXPECT_NEAR(glm::dot(ball.position - start, right), 40.0f * metresPerPixel, 1e-4f);
  EXPECT_EQ(ui_->selectedBody(), 0);
}

TEST(SimulationThread, PlaceBodyMovesTheBodyBetweenSteps) {
  const SceneFile scene = sceneWithBall(R"({"type": "sphere", "name": "ball", "position": [0.4, 0.2, 0.0],
      "radius": 0.08, "motion": "kinematic", "velocity": [0.0, 0.0, 0.1]})");
  SimulationThread sim(2);
  sim.load(scene);
  sim.waitIdle();
  const auto before = sim.snapshot()->frame;
  sim.placeBody(0, {0.5f, 0.3f, 0.0f}, {1.0f, 0.0f, 0.0f});
  sim.placeBody(7, {9.0f, 9.0f, 9.0f}, {0.0f, 0.0f, 0.0f});  // no such body: nothing
  sim.waitIdle();
  const auto placed = sim.snapshot()->frame;
  ASSERT_NE(placed, before);
  EXPECT_EQ(placed->step, 0);
  EXPECT_EQ(placed->bodies.at(0).position, glm::vec3(0.5f, 0.3f, 0.0f));
  EXPECT_EQ(placed->bodyStates.at(0).velocity, glm::vec3(1.0f, 0.0f, 0.0f));
  EXPECT_EQ(placed->bodyStates.at(0).motion, BodyMotion::Kinematic);
  EXPECT_EQ(before->bodies.at(0).position, glm::vec3(0.4f, 0.2f, 0.0f));  // published frames never change
  sim.stepOnce();
  sim.waitIdle();
  const auto stepped = sim.snapshot()->frame;
  EXPECT_EQ(stepped->step, 1);
  const float dt = float(stepped->time);
  EXPECT_NEAR(stepped->bodies.at(0).position.x, 0.5f + dt, 1e-5f);  // kinematic: on at the placed velocity
}

}  // namespace
}  // namespace eddy
