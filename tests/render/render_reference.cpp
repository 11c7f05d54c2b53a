// render_reference OUT_DIR: writes the reference-image test's scenes as OUT_DIR/<name>.png. Only
// scripts/regenerate-reference-images runs it, deliberately; the test itself never writes references.
#include <cstdio>
#include <exception>
#include <string>

#include "reference_scenes.h"

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: render_reference OUT_DIR\n");
    return 2;
  }
  try {
    auto renderer = eddy::OffscreenRenderer::create(320, 180);
    for (const auto& scene : eddy::reference::scenes()) {
      const std::string path = std::string(argv[1]) + "/" + scene.name + ".png";
      eddy::writePng(path, scene.render(*renderer));
      std::printf("wrote %s\n", path.c_str());
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "render_reference: %s\n", e.what());
    return 1;
  }
  return 0;
}
