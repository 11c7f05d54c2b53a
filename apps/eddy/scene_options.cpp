#include "apps/eddy/scene_options.h"

#include "apps/eddy/scene_render.h"
#include "engine/error.h"
#include "sim/world.h"

namespace eddy {

void parseSceneOption(cli::Args& a, const std::string& arg, SceneOptions& o, const std::string& command) {
  if (arg == "--set") {
    o.sets.push_back(a.value(arg));
  } else if (arg == "--threads") {
    o.threads = int(a.integer(arg, 0, 1024));
  } else if (arg == "--seed") {
    o.seed = a.integer(arg, 0, (1LL << 62));
  } else if (arg == "--width") {
    o.width = int(a.integer(arg, 1, 16384));
  } else if (arg == "--height") {
    o.height = int(a.integer(arg, 1, 16384));
  } else if (!arg.empty() && arg[0] == '-') {
    throw InputError(
        describe("", arg, "unknown option for 'eddy " + command + "' (see eddy " + command + " --help)"));
  } else if (o.scenePath.empty()) {
    o.scenePath = arg;
  } else {
    throw InputError(describe("", arg, "unexpected argument: eddy " + command + " takes one scene file"));
  }
}

LoadedScene loadScene(const SceneOptions& o, World& world, const std::string& command) {
  if (o.scenePath.empty()) {
    throw InputError("missing SCENE.json (see eddy " + command + " --help)");
  }
  cli::applyThreads(o.threads);
  LoadedScene l;
  l.scene = loadSceneFile(o.scenePath);
  l.camera = readCamera(l.scene.camera, l.scene.path);
  l.render = readRenderSettings(l.scene.render, l.scene.path);
  if (o.width) l.render.width = o.width;
  if (o.height) l.render.height = o.height;
  world.load(l.scene, std::uint64_t(o.seed), o.sets);
  return l;
}

}  // namespace eddy
