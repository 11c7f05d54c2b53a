#include "sim/bodies/mesh.h"

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <numeric>
#include <sstream>
#include <string_view>
#include <unordered_map>

#include <glm/geometric.hpp>
#include <glm/vec3.hpp>

#include "engine/error.h"
#include "engine/parallel.h"

namespace eddy {
namespace {

[[noreturn]] void fail(const std::string& sceneFile, const std::string& field, const std::string& path,
                       const std::string& message) {
  throw InputError(describe(sceneFile, field, excerpt(path, 1024) + ": " + message));
}

std::string formatPoint(const glm::vec3& p) {
  std::ostringstream s;
  s << "(" << p.x << ", " << p.y << ", " << p.z << ")";
  return s.str();
}

bool isSpace(char c) {
  return c == ' ' || c == '\t' || c == '\r' || c == '\f' || c == '\v';
}

// The whitespace-separated words of a line.
std::vector<std::string_view> words(std::string_view line) {
  std::vector<std::string_view> out;
  std::size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && isSpace(line[i])) ++i;
    const std::size_t start = i;
    while (i < line.size() && !isSpace(line[i])) ++i;
    if (i > start) out.push_back(line.substr(start, i - start));
  }
  return out;
}

}  // namespace

ObjMesh parseObj(const std::string& text, const std::string& path, const std::string& sceneFile,
                 const std::string& field) {
  ObjMesh mesh;
  std::vector<int> faceLine;  // the line of each triangle, for the range check
  std::vector<long long> corners;
  std::size_t start = 0;
  int lineNumber = 0;
  while (start < text.size()) {
    std::size_t end = text.find('\n', start);
    if (end == std::string::npos) end = text.size();
    const std::string_view line(text.data() + start, end - start);
    start = end + 1;
    ++lineNumber;
    const auto at = [&](const std::string& message) {
      fail(sceneFile, field, path, "line " + std::to_string(lineNumber) + ": " + message);
    };
    const std::vector<std::string_view> w = words(line);
    if (w.empty() || w[0][0] == '#') continue;
    if (w[0] == "v") {
      if (w.size() < 4) at("a vertex needs three coordinates (v x y z)");
      glm::vec3 p;
      for (int a = 0; a < 3; ++a) {
        const std::string_view s = w[std::size_t(a) + 1];
        double value = 0.0;
        const auto [ptr, ec] = std::from_chars(s.data(), s.data() + s.size(), value);
        if (ec != std::errc() || ptr != s.data() + s.size() || !std::isfinite(value) || std::abs(value) > 1e6)
          at("vertex coordinate '" + excerpt(std::string(s)) + "' is not a finite number within +-1e6");
        p[a] = float(value);
      }
      mesh.vertices.push_back(p);
    } else if (w[0] == "f") {
      if (w.size() < 4) at("a face needs at least three vertices");
      corners.clear();
      for (std::size_t k = 1; k < w.size(); ++k) {
        // v, v/vt, v//vn or v/vt/vn: the vertex index is the part before the first '/'.
        std::string_view s = w[k];
        s = s.substr(0, s.find('/'));
        long long index = 0;
        const auto [ptr, ec] = std::from_chars(s.data(), s.data() + s.size(), index);
        if (s.empty() || ec != std::errc() || ptr != s.data() + s.size())
          at("face vertex '" + excerpt(std::string(w[k])) + "' is not an index (v, v/vt, v//vn or v/vt/vn)");
        if (index == 0) at("vertex index 0 (OBJ indices start at 1; negative ones count back)");
        if (index < 0) {
          // Relative to the vertices read so far: -1 is the last one.
          if (index < -static_cast<long long>(mesh.vertices.size()))
            at("vertex index " + std::to_string(index) + " is out of range (" +
               std::to_string(mesh.vertices.size()) + " vertices read so far)");
          index += static_cast<long long>(mesh.vertices.size());
        } else {
          index -= 1;  // checked against the final vertex count below
          if (index >= (1LL << 30)) at("vertex index " + std::to_string(index + 1) + " is out of range");
        }
        corners.push_back(index);
      }
      for (std::size_t k = 1; k + 1 < corners.size(); ++k) {  // fan triangulation
        mesh.triangles.push_back({int(corners[0]), int(corners[k]), int(corners[k + 1])});
        faceLine.push_back(lineNumber);
      }
    }
  }
  for (std::size_t t = 0; t < mesh.triangles.size(); ++t)
    for (int v : mesh.triangles[t])
      if (v >= int(mesh.vertices.size()))
        fail(sceneFile, field, path,
             "line " + std::to_string(faceLine[t]) + ": vertex index " + std::to_string(v + 1) +
                 " is out of range (the file has " + std::to_string(mesh.vertices.size()) + " vertices)");
  if (mesh.triangles.empty())
    fail(sceneFile, field, path,
         "has no triangles (no 'f' lines; " + std::to_string(mesh.vertices.size()) + " vertices)");
  return mesh;
}

ObjMesh readObj(const std::string& path, const std::string& sceneFile, const std::string& field) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec))
    fail(sceneFile, field, path, "is a directory, not an OBJ file");
  // Not a device or a pipe (which could block or never end).
  if (std::filesystem::exists(path, ec) && !std::filesystem::is_regular_file(path, ec))
    fail(sceneFile, field, path, "is not a regular file");
  std::ifstream in(path, std::ios::binary);
  if (!in) fail(sceneFile, field, path, std::string("cannot be opened: ") + std::strerror(errno));
  in.seekg(0, std::ios::end);
  const std::streamoff size = in.tellg();
  in.seekg(0, std::ios::beg);
  if (size < 0) fail(sceneFile, field, path, "cannot be read");
  if (std::size_t(size) > kMaxObjBytes)
    fail(sceneFile, field, path,
         "is " + std::to_string(size) + " bytes, over the " + std::to_string(kMaxObjBytes >> 20) +
             " MiB an OBJ mesh may have (kMaxObjBytes in sim/bodies/mesh.h); simplify the mesh");
  std::string text(std::size_t(size), '\0');
  if (!in.read(text.data(), size)) fail(sceneFile, field, path, "cannot be read");
  return parseObj(text, path, sceneFile, field);
}

std::string resolveMeshPath(const std::string& name, const std::string& sceneFile, const std::string& field) {
  namespace fs = std::filesystem;
  if (name.empty()) throw InputError(describe(sceneFile, field, "is empty: name an OBJ file"));
  std::vector<std::string> tried;
  const fs::path p(name);
  if (p.is_absolute()) {
    tried.push_back(name);
  } else {
    const fs::path dir = fs::path(sceneFile).parent_path();
    if (!dir.empty()) tried.push_back((dir / p).lexically_normal().string());
    const std::string here = p.lexically_normal().string();
    if (std::find(tried.begin(), tried.end(), here) == tried.end()) tried.push_back(here);
  }
  for (const std::string& t : tried) {
    std::error_code ec;
    if (fs::exists(t, ec)) return t;
  }
  std::string list;
  for (const std::string& t : tried) list += (list.empty() ? "" : ", ") + excerpt(t, 1024);
  throw InputError(describe(sceneFile, field,
                            "mesh file '" + excerpt(name, 1024) + "' not found (tried " + list +
                                "; a relative name is looked up beside the scene file, then in the current "
                                "directory)"));
}

namespace {

using dvec3 = glm::dvec3;

// Where on a triangle the closest point lies (Ericson, Real-Time Collision Detection 5.1.5).
enum Region : int { kFace = 0, kVertexA, kVertexB, kVertexC, kEdgeAB, kEdgeBC, kEdgeCA };

dvec3 closestOnTriangle(const dvec3& p, const dvec3& a, const dvec3& b, const dvec3& c, int& region) {
  const dvec3 ab = b - a, ac = c - a, ap = p - a;
  const double d1 = glm::dot(ab, ap), d2 = glm::dot(ac, ap);
  if (d1 <= 0.0 && d2 <= 0.0) return region = kVertexA, a;
  const dvec3 bp = p - b;
  const double d3 = glm::dot(ab, bp), d4 = glm::dot(ac, bp);
  if (d3 >= 0.0 && d4 <= d3) return region = kVertexB, b;
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0) return region = kEdgeAB, a + ab * (d1 / (d1 - d3));
  const dvec3 cp = p - c;
  const double d5 = glm::dot(ab, cp), d6 = glm::dot(ac, cp);
  if (d6 >= 0.0 && d5 <= d6) return region = kVertexC, c;
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0) return region = kEdgeCA, a + ac * (d2 / (d2 - d6));
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0.0 && d4 - d3 >= 0.0 && d5 - d6 >= 0.0)
    return region = kEdgeBC, b + (c - b) * ((d4 - d3) / ((d4 - d3) + (d5 - d6)));
  const double sum = va + vb + vc;
  if (!(sum > 0.0)) {
    // A degenerate (collinear) triangle that no region above claimed: its nearest edge.
    int r0, r1, r2;
    const dvec3 e0 = closestOnTriangle(p, a, b, b, r0), e1 = closestOnTriangle(p, b, c, c, r1),
                e2 = closestOnTriangle(p, c, a, a, r2);
    const double l0 = glm::dot(p - e0, p - e0), l1 = glm::dot(p - e1, p - e1), l2 = glm::dot(p - e2, p - e2);
    if (l0 <= l1 && l0 <= l2) return region = kEdgeAB, e0;
    if (l1 <= l2) return region = kEdgeBC, e1;
    return region = kEdgeCA, e2;
  }
  return region = kFace, a + ab * (vb / sum) + ac * (vc / sum);
}

dvec3 safeNormalize(const dvec3& v) {
  const double l = glm::length(v);
  return l > 0.0 ? v / l : dvec3(0.0);
}

std::uint64_t edgeKey(int a, int b) {
  return (std::uint64_t(std::uint32_t(std::min(a, b))) << 32) | std::uint32_t(std::max(a, b));
}

std::atomic<std::uint64_t> nextId{1};

}  // namespace

// An AABB tree over the triangles, with their pseudonormals, for exact nearest-triangle queries.
struct MeshSdf::Tree {
  struct Node {
    dvec3 lo{0.0}, hi{0.0};
    int left = -1, right = -1;  // children; -1 in a leaf
    int begin = 0, end = 0;     // a leaf's triangles: order[begin, end)
  };
  std::vector<Node> nodes;
  std::vector<int> order;
  std::vector<std::array<dvec3, 3>> corner;
  std::vector<dvec3> face;                   // unit face normals
  std::vector<std::array<dvec3, 3>> edge;    // per triangle: the pseudonormals of edges ab, bc, ca
  std::vector<std::array<dvec3, 3>> vertex;  // per triangle: the pseudonormals of corners a, b, c

  struct Nearest {
    double d2 = INFINITY;
    dvec3 point{0.0};
    int triangle = -1, region = kFace;
  };

  void consider(const dvec3& p, int t, Nearest& best) const {
    int region;
    const dvec3 q = closestOnTriangle(p, corner[t][0], corner[t][1], corner[t][2], region);
    const double d2 = glm::dot(p - q, p - q);
    if (d2 < best.d2) best = {d2, q, t, region};
  }

  static double boxDistance2(const Node& n, const dvec3& p) {
    const dvec3 d = glm::max(glm::max(n.lo - p, p - n.hi), dvec3(0.0));
    return glm::dot(d, d);
  }

  int build(int begin, int end) {
    Node n;
    n.lo = dvec3(INFINITY), n.hi = dvec3(-INFINITY);
    dvec3 clo(INFINITY), chi(-INFINITY);
    for (int i = begin; i < end; ++i) {
      const auto& c = corner[std::size_t(order[std::size_t(i)])];
      for (const dvec3& v : c) n.lo = glm::min(n.lo, v), n.hi = glm::max(n.hi, v);
      const dvec3 centroid = (c[0] + c[1] + c[2]) / 3.0;
      clo = glm::min(clo, centroid), chi = glm::max(chi, centroid);
    }
    const int index = int(nodes.size());
    nodes.push_back(n);
    if (end - begin <= 4) {
      nodes[std::size_t(index)].begin = begin, nodes[std::size_t(index)].end = end;
      return index;
    }
    const dvec3 extent = chi - clo;
    const int axis = extent.x >= extent.y && extent.x >= extent.z ? 0 : extent.y >= extent.z ? 1 : 2;
    const int mid = (begin + end) / 2;
    std::nth_element(order.begin() + begin, order.begin() + mid, order.begin() + end, [&](int a, int b) {
      const auto &ca = corner[std::size_t(a)], &cb = corner[std::size_t(b)];
      return ca[0][axis] + ca[1][axis] + ca[2][axis] < cb[0][axis] + cb[1][axis] + cb[2][axis];
    });
    const int left = build(begin, mid), right = build(mid, end);
    nodes[std::size_t(index)].left = left, nodes[std::size_t(index)].right = right;
    return index;
  }

  // The nearest point of any triangle to p; `best` may hold a bound found before (it only shrinks).
  void nearest(const dvec3& p, Nearest& best) const {
    int stack[128];
    int top = 0;
    stack[top++] = 0;
    while (top > 0) {
      const Node& n = nodes[std::size_t(stack[--top])];
      if (boxDistance2(n, p) >= best.d2) continue;
      if (n.left < 0) {
        for (int i = n.begin; i < n.end; ++i) consider(p, order[std::size_t(i)], best);
        continue;
      }
      const double dl = boxDistance2(nodes[std::size_t(n.left)], p),
                   dr = boxDistance2(nodes[std::size_t(n.right)], p);
      // The nearer child is searched first (pushed last).
      if (dl < dr) {
        if (dr < best.d2) stack[top++] = n.right;
        if (dl < best.d2) stack[top++] = n.left;
      } else {
        if (dl < best.d2) stack[top++] = n.left;
        if (dr < best.d2) stack[top++] = n.right;
      }
    }
  }

  // The signed distance at p: the nearest point's distance, its sign from the pseudonormal of the feature it
  // lies on. `hint` (a triangle near p, or -1) seeds the search; the nearest triangle is returned in it.
  double signedDistance(const dvec3& p, int& hint) const {
    Nearest best;
    if (hint >= 0) consider(p, hint, best);
    nearest(p, best);
    hint = best.triangle;
    const int t = best.triangle;
    dvec3 n;
    switch (best.region) {
      case kVertexA:
      case kVertexB:
      case kVertexC:
        n = vertex[std::size_t(t)][std::size_t(best.region - kVertexA)];
        break;
      case kEdgeAB:
      case kEdgeBC:
      case kEdgeCA:
        n = edge[std::size_t(t)][std::size_t(best.region - kEdgeAB)];
        break;
      default:
        n = face[std::size_t(t)];
    }
    const double d = std::sqrt(best.d2);
    return glm::dot(p - best.point, n) < 0.0 ? -d : d;
  }
};

MeshSdf::~MeshSdf() = default;

MeshSdf::MeshSdf(ObjMesh mesh, const std::string& path, const std::string& sceneFile,
                 const std::string& field)
    : path_(path), tree_(std::make_unique<Tree>()), id_(nextId.fetch_add(1)) {
  // Weld vertices at exactly the same position; drop triangles that then repeat a vertex (no area).
  {
    struct Hash {
      std::size_t operator()(const glm::vec3& v) const {
        std::uint32_t b[3];
        std::memcpy(b, &v, sizeof b);
        return std::size_t((b[0] * 73856093u) ^ (b[1] * 19349663u) ^ (b[2] * 83492791u));
      }
    };
    std::unordered_map<glm::vec3, int, Hash> index;
    std::vector<int> remap(mesh.vertices.size());
    for (std::size_t v = 0; v < mesh.vertices.size(); ++v) {
      glm::vec3 p = mesh.vertices[v];
      p += glm::vec3(0.0f);  // -0 and +0 weld (the sum turns -0 into +0)
      const auto [it, inserted] = index.try_emplace(p, int(mesh_.vertices.size()));
      if (inserted) mesh_.vertices.push_back(p);
      remap[v] = it->second;
    }
    for (const auto& t : mesh.triangles) {
      const std::array<int, 3> r = {remap[std::size_t(t[0])], remap[std::size_t(t[1])],
                                    remap[std::size_t(t[2])]};
      if (r[0] != r[1] && r[1] != r[2] && r[2] != r[0]) mesh_.triangles.push_back(r);
    }
  }
  if (mesh_.triangles.empty()) fail(sceneFile, field, path, "has no triangles with three distinct vertices");

  // Closed and consistently oriented: each edge in exactly two triangles, which run it in opposite
  // directions.
  struct Edge {
    int count = 0, forward = 0;  // triangles at the edge; of them, those that run it from low to high index
    int triangle[2] = {-1, -1}, slot[2] = {0, 0};
  };
  std::unordered_map<std::uint64_t, Edge> edges;
  edges.reserve(mesh_.triangles.size() * 2);
  for (std::size_t t = 0; t < mesh_.triangles.size(); ++t)
    for (int k = 0; k < 3; ++k) {
      const int a = mesh_.triangles[t][std::size_t(k)], b = mesh_.triangles[t][std::size_t((k + 1) % 3)];
      Edge& e = edges[edgeKey(a, b)];
      if (e.count < 2) e.triangle[e.count] = int(t), e.slot[e.count] = k;
      ++e.count;
      e.forward += a < b ? 1 : 0;
    }
  std::size_t open = 0, crowded = 0, misoriented = 0;
  std::uint64_t firstOpen = 0, firstCrowded = 0, firstMisoriented = 0;
  for (const auto& [key, e] : edges) {
    if (e.count == 1 && open++ == 0) firstOpen = key;
    if (e.count > 2 && crowded++ == 0) firstCrowded = key;
    if (e.count == 2 && e.forward != 1 && misoriented++ == 0) firstMisoriented = key;
  }
  const auto describeEdge = [&](std::uint64_t key) {
    return "the edge from " + formatPoint(mesh_.vertices[std::size_t(key >> 32)]) + " to " +
           formatPoint(mesh_.vertices[std::size_t(key & 0xffffffffu)]);
  };
  if (open || crowded) {
    std::string m =
        "the mesh is not closed (watertight): every edge must be shared by exactly two triangles, but ";
    if (open)
      m += std::to_string(open) + " edges belong to one triangle only (first: " + describeEdge(firstOpen) +
           ")";
    if (open && crowded) m += " and ";
    if (crowded)
      m += std::to_string(crowded) + " edges to more than two (first: " + describeEdge(firstCrowded) + ")";
    fail(sceneFile, field, path, m + "; a mesh body must enclose its solid");
  }
  if (misoriented)
    fail(sceneFile, field, path,
         "the mesh's triangles are not consistently oriented: at " + std::to_string(misoriented) +
             " edges (first: " + describeEdge(firstMisoriented) +
             ") both triangles run the edge the same way; wind every face the same way round");

  // Volume by the divergence theorem; a mesh wound inside out is turned outward.
  const auto signedVolume = [&] {
    double v = 0.0;
    for (const auto& t : mesh_.triangles) {
      const dvec3 a(mesh_.vertices[std::size_t(t[0])]), b(mesh_.vertices[std::size_t(t[1])]),
          c(mesh_.vertices[std::size_t(t[2])]);
      v += glm::dot(a, glm::cross(b, c));
    }
    return v / 6.0;
  };
  volume_ = signedVolume();
  if (volume_ < 0.0) {
    for (auto& t : mesh_.triangles) std::swap(t[1], t[2]);
    volume_ = -volume_;
    // The edges' triangle slots now name other edges; only the triangles matter below.
    for (auto& [key, e] : edges)
      for (int s = 0; s < 2; ++s) e.slot[s] = 2 - e.slot[s];  // (a, c, b): ab -> slot 2, bc -> 1, ca -> 0
  }
  if (!(volume_ > 0.0)) fail(sceneFile, field, path, "the mesh encloses no volume");

  // Pseudonormals: faces; edges the sum of their two faces' normals; vertices the angle-weighted sum.
  Tree& tree = *tree_;
  const std::size_t nt = mesh_.triangles.size();
  tree.corner.resize(nt);
  tree.face.resize(nt);
  tree.edge.resize(nt);
  tree.vertex.resize(nt);
  std::vector<dvec3> vertexNormal(mesh_.vertices.size(), dvec3(0.0));
  lower_ = glm::vec3(INFINITY), upper_ = glm::vec3(-INFINITY);
  for (std::size_t t = 0; t < nt; ++t) {
    for (int k = 0; k < 3; ++k) {
      const glm::vec3 v = mesh_.vertices[std::size_t(mesh_.triangles[t][std::size_t(k)])];
      tree.corner[t][std::size_t(k)] = dvec3(v);
      lower_ = glm::min(lower_, v), upper_ = glm::max(upper_, v);
    }
    const auto& c = tree.corner[t];
    tree.face[t] = safeNormalize(glm::cross(c[1] - c[0], c[2] - c[0]));
    for (int k = 0; k < 3; ++k) {
      const dvec3 e1 = safeNormalize(c[std::size_t((k + 1) % 3)] - c[std::size_t(k)]),
                  e2 = safeNormalize(c[std::size_t((k + 2) % 3)] - c[std::size_t(k)]);
      const double angle = std::acos(std::clamp(glm::dot(e1, e2), -1.0, 1.0));
      vertexNormal[std::size_t(mesh_.triangles[t][std::size_t(k)])] += angle * tree.face[t];
    }
  }
  for (const auto& [key, e] : edges) {
    const dvec3 n = tree.face[std::size_t(e.triangle[0])] + tree.face[std::size_t(e.triangle[1])];
    for (int s = 0; s < 2; ++s) tree.edge[std::size_t(e.triangle[s])][std::size_t(e.slot[s])] = n;
  }
  for (std::size_t t = 0; t < nt; ++t)
    for (int k = 0; k < 3; ++k)
      tree.vertex[t][std::size_t(k)] = vertexNormal[std::size_t(mesh_.triangles[t][std::size_t(k)])];
  tree.order.resize(nt);
  std::iota(tree.order.begin(), tree.order.end(), 0);
  tree.nodes.reserve(2 * nt);
  tree.build(0, int(nt));

  // The lattice: kMeshCells cells along the largest extent, kMeshMargin more on each side.
  const glm::vec3 extent = upper_ - lower_;
  const float h = std::max(std::max(extent.x, extent.y), extent.z) / float(kMeshCells);
  if (!(h > 0.0f)) fail(sceneFile, field, path, "the mesh has no extent");
  GridGeometry g;
  g.spacing = h;
  g.origin = lower_ - float(kMeshMargin) * h;
  g.shape.nx = int(std::ceil(extent.x / h)) + 2 * kMeshMargin + 1;
  g.shape.ny = int(std::ceil(extent.y / h)) + 2 * kMeshMargin + 1;
  g.shape.nz = int(std::ceil(extent.z / h)) + 2 * kMeshMargin + 1;
  grid_.reset(g);
  parallel::forEach(0, std::size_t(g.shape.nz), [&](std::size_t k) {
    int hint = -1;
    for (int j = 0; j < g.shape.ny; ++j)
      for (int i = 0; i < g.shape.nx; ++i)
        grid_.at(i, j, int(k)) = float(tree.signedDistance(dvec3(g.position(i, j, int(k))), hint));
  });
}

float MeshSdf::distance(const glm::vec3& p) const {
  const glm::vec3 q = glm::clamp(p, grid_.origin(), grid_.geometry().extentMax());
  const glm::vec3 outside = p - q;
  const float inside = grid_.sample(q);
  return glm::dot(outside, outside) > 0.0f ? glm::length(outside) + inside : inside;
}

float MeshSdf::exactDistance(const glm::vec3& p) const {
  int hint = -1;
  return float(tree_->signedDistance(dvec3(p), hint));
}

glm::vec3 MeshSdf::bounds() const {
  return glm::max(glm::abs(lower_), glm::abs(upper_));
}

std::shared_ptr<const MeshSdf> loadMeshSdf(const std::string& path, float scale, const std::string& sceneFile,
                                           const std::string& field) {
  ObjMesh mesh = readObj(path, sceneFile, field);
  for (glm::vec3& v : mesh.vertices) v *= scale;
  return std::make_shared<const MeshSdf>(std::move(mesh), path, sceneFile, field);
}

}  // namespace eddy
