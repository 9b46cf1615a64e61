// Tetrahedralization of closed surfaces by the external tetgen program (never linked).
// SPDX-License-Identifier: GPL-3.0-or-later
#include "brenier/volume/tetrahedralize.h"

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <numeric>
#include <random>
#include <sstream>
#include <thread>
#include <vector>

#include "brenier/core/error.h"
#include "brenier/geometry/areas_volumes.h"
#include "brenier/io/mesh_io.h"
#include "brenier/mesh/topology.h"

extern char** environ;

namespace brenier {
namespace fs = std::filesystem;
namespace {

// A temporary folder removed when it goes out of scope.
class ScratchDir {
 public:
  ScratchDir() {
    std::random_device rd;
    for (int attempt = 0; attempt < 100; ++attempt) {
      fs::path p = fs::temp_directory_path() /
                   ("brenier-tetgen-" + std::to_string(::getpid()) + "-" + std::to_string(rd()));
      std::error_code ec;
      if (fs::create_directory(p, ec)) {
        path_ = p;
        return;
      }
    }
    throw IoError("tetrahedralize: cannot create a temporary folder in " +
                  fs::temp_directory_path().string());
  }
  ~ScratchDir() {
    std::error_code ec;
    fs::remove_all(path_, ec);
  }
  ScratchDir(const ScratchDir&) = delete;
  ScratchDir& operator=(const ScratchDir&) = delete;
  const fs::path& path() const { return path_; }

 private:
  fs::path path_;
};

std::string find_executable(const std::string& exe) {
  if (exe.find('/') != std::string::npos) {
    return ::access(exe.c_str(), X_OK) == 0 ? exe : std::string();
  }
  const char* path = std::getenv("PATH");
  if (!path) return {};
  std::stringstream ss(path);
  std::string dir;
  while (std::getline(ss, dir, ':')) {
    if (dir.empty()) dir = ".";
    const fs::path candidate = fs::path(dir) / exe;
    std::error_code ec;
    if (fs::is_regular_file(candidate, ec) && ::access(candidate.c_str(), X_OK) == 0)
      return candidate.string();
  }
  return {};
}

std::string tail_of_file(const fs::path& p, std::size_t max_lines = 12) {
  std::ifstream in(p);
  std::vector<std::string> lines;
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty()) continue;
    lines.push_back(line);
    if (lines.size() > 4 * max_lines) lines.erase(lines.begin(), lines.begin() + 2 * max_lines);
  }
  std::string out;
  const std::size_t start = lines.size() > max_lines ? lines.size() - max_lines : 0;
  for (std::size_t i = start; i < lines.size(); ++i) out += lines[i] + "\n";
  return out;
}

void write_smesh(const fs::path& p, const SurfaceMesh& s) {
  std::ofstream out(p);
  if (!out) throw IoError("tetrahedralize: cannot write " + p.string());
  char buf[128];
  out << "# surface for tetgen\n" << s.V.rows() << " 3 0 0\n";
  for (Index i = 0; i < s.V.rows(); ++i) {
    std::snprintf(buf, sizeof buf, "%lld %.17g %.17g %.17g\n", static_cast<long long>(i),
                  s.V(i, 0), s.V(i, 1), s.V(i, 2));
    out << buf;
  }
  out << s.F.rows() << " 0\n";
  for (Index f = 0; f < s.F.rows(); ++f)
    out << "3 " << s.F(f, 0) << ' ' << s.F(f, 1) << ' ' << s.F(f, 2) << '\n';
  out << "0\n0\n";
  if (!out) throw IoError("tetrahedralize: cannot write " + p.string());
}

}  // namespace

bool tetgen_available(const std::string& executable) {
  return !find_executable(executable).empty();
}

TetrahedralizeResult tetrahedralize(const SurfaceMesh& surface,
                                    const TetrahedralizeOptions& options) {
  const auto t0 = std::chrono::steady_clock::now();
  validate(surface, "tetrahedralize input");
  const Index n = static_cast<Index>(surface.V.rows());
  if (n < 4 || surface.F.rows() < 4)
    throw InputError("tetrahedralize: a closed surface needs at least 4 vertices and 4 faces");
  const std::string exe = find_executable(options.executable);
  if (exe.empty())
    throw InputError("tetrahedralize: the program '" + options.executable +
                     "' was not found on PATH; install TetGen (Debian/Ubuntu: apt install "
                     "tetgen) or give its path");
  if (!(options.timeout_seconds > 0))
    throw InputError("tetrahedralize: timeout_seconds must be > 0");

  TetrahedralizeResult result;
  SurfaceMesh repaired;
  const SurfaceMesh* input_surface = &surface;
  if (options.check_self_intersections) {
    const auto ts = std::chrono::steady_clock::now();
    const SelfIntersectionReport si = find_self_intersections(surface);
    if (si.intersecting_pairs > 0) {
      const std::string what = "tetrahedralize: the surface self-intersects: " + describe(si, surface);
      if (!options.repair_self_intersections)
        throw InputError(what + "; TetGen refuses such input (enable the repair, or fix the surface)");
      result.repair = repair_self_intersections(surface, options.repair);
      if (!result.repair.repaired)
        throw InputError(what + "; " + result.repair.message);
      repaired = result.repair.mesh;
      input_surface = &repaired;
    } else {
      result.repair.repaired = true;
      result.repair.message = "no self-intersection";
    }
    result.repair.mesh = SurfaceMesh{};  // the tet mesh holds the positions
    result.self_intersection_seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - ts).count();
  }
  const SurfaceMesh& surf = *input_surface;

  ScratchDir dir;
  const fs::path input = dir.path() / "surface.smesh";
  const fs::path log = dir.path() / "tetgen.log";
  write_smesh(input, surf);

  std::string sw = options.switches;
  if (!sw.empty() && sw[0] == '-') sw.erase(0, 1);
  if (options.max_volume > 0) {
    char buf[64];
    std::snprintf(buf, sizeof buf, "a%.17g", options.max_volume);
    sw += buf;
  }
  if (options.quiet && sw.find('Q') == std::string::npos) sw += "Q";
  const std::string arg = "-" + sw;

  result.command = exe + " " + arg + " " + input.filename().string();

  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 0, "/dev/null", O_RDONLY, 0);
  posix_spawn_file_actions_addopen(&actions, 1, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_adddup2(&actions, 1, 2);
  // Line-buffered output through coreutils' stdbuf when present, so that TetGen's diagnostics
  // (e.g. "Found N pairs of faces are intersecting") reach the log even when it aborts.
  const std::string stdbuf = find_executable("stdbuf");
  std::vector<std::string> argv_s = {exe, arg, input.string()};
  if (!stdbuf.empty()) argv_s.insert(argv_s.begin(), {stdbuf, "-oL", "-eL"});
  std::vector<char*> argv;
  for (auto& a : argv_s) argv.push_back(a.data());
  argv.push_back(nullptr);
  pid_t pid = 0;
  const int rc = posix_spawn(&pid, argv_s[0].c_str(), &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  if (rc != 0)
    throw InputError("tetrahedralize: cannot start '" + exe + "': " + std::strerror(rc));

  int status = 0;
  bool timed_out = false;
  const auto deadline =
      std::chrono::steady_clock::now() + std::chrono::duration<double>(options.timeout_seconds);
  auto sleep = std::chrono::milliseconds(2);
  for (;;) {
    const pid_t w = ::waitpid(pid, &status, WNOHANG);
    if (w == pid) break;
    if (w < 0 && errno != EINTR) throw InputError("tetrahedralize: waitpid failed");
    if (std::chrono::steady_clock::now() > deadline) {
      ::kill(pid, SIGKILL);
      ::waitpid(pid, &status, 0);
      timed_out = true;
      break;
    }
    std::this_thread::sleep_for(sleep);
    sleep = std::min(sleep * 2, std::chrono::milliseconds(50));
  }
  result.log_tail = tail_of_file(log);
  const std::string context = "\n  command: " + result.command + "\n  tetgen output (last lines):\n" +
                              result.log_tail;
  if (timed_out) {
    throw NumericalError("tetrahedralize: tetgen did not finish within " +
                         std::to_string(options.timeout_seconds) + " s and was killed" + context);
  }
  if (WIFSIGNALED(status)) {
    throw InputError("tetrahedralize: tetgen crashed (signal " + std::to_string(WTERMSIG(status)) +
                     "); a self-intersecting or non-closed surface is the usual cause" + context);
  }
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
    throw InputError("tetrahedralize: tetgen failed (exit status " +
                     std::to_string(WEXITSTATUS(status)) +
                     "); a self-intersecting or non-closed surface is the usual cause" + context);
  }
  const fs::path node = dir.path() / "surface.1.node";
  if (!fs::exists(node) || !fs::exists(dir.path() / "surface.1.ele"))
    throw InputError("tetrahedralize: tetgen wrote no surface.1.node/.ele" + context);
  TetMesh raw;
  try {
    raw = read_tet_mesh(node);
  } catch (const Error& e) {
    throw InputError(std::string("tetrahedralize: cannot read tetgen's output: ") + e.what() +
                     context);
  }
  const Index m = static_cast<Index>(raw.V.rows());
  if (m < n)
    throw InputError("tetrahedralize: tetgen returned " + std::to_string(m) +
                     " vertices, fewer than the surface's " + std::to_string(n) +
                     " (duplicate input vertices?)" + context);

  // Where each input vertex went: the first n in order when they match, else by coordinates.
  const double scale = std::max(1.0, surf.V.cwiseAbs().maxCoeff());
  const double tol = 1e-9 * scale;
  auto close = [&](Index out, Index in) {
    return (raw.V.row(out) - surf.V.row(in)).cwiseAbs().maxCoeff() <= tol;
  };
  std::vector<Index> out_of_in(n, -1);
  bool in_order = true;
  for (Index i = 0; i < n && in_order; ++i) in_order = close(i, i);
  if (in_order) {
    std::iota(out_of_in.begin(), out_of_in.end(), Index{0});
  } else {
    result.reordered = true;
    // Match by sorting both point sets lexicographically on rounded coordinates.
    std::map<std::array<long long, 3>, std::vector<Index>> buckets;
    auto key = [&](const Eigen::RowVector3d& p) {
      return std::array<long long, 3>{std::llround(p(0) / (1e3 * tol)),
                                      std::llround(p(1) / (1e3 * tol)),
                                      std::llround(p(2) / (1e3 * tol))};
    };
    for (Index j = 0; j < m; ++j) buckets[key(raw.V.row(j))].push_back(j);
    std::vector<char> used(m, 0);
    for (Index i = 0; i < n; ++i) {
      const auto k = key(surf.V.row(i));
      Index found = -1;
      for (long long dx = -1; dx <= 1 && found < 0; ++dx)
        for (long long dy = -1; dy <= 1 && found < 0; ++dy)
          for (long long dz = -1; dz <= 1 && found < 0; ++dz) {
            auto it = buckets.find({k[0] + dx, k[1] + dy, k[2] + dz});
            if (it == buckets.end()) continue;
            for (Index j : it->second)
              if (!used[j] && close(j, i)) {
                found = j;
                break;
              }
          }
      if (found < 0)
        throw InputError("tetrahedralize: surface vertex " + std::to_string(i) +
                         " is missing from tetgen's output (moved or merged)" + context);
      used[found] = 1;
      out_of_in[i] = found;
    }
  }
  // New numbering: input vertices first, then the rest in tetgen's order.
  std::vector<Index> new_of_out(m, -1);
  for (Index i = 0; i < n; ++i) new_of_out[out_of_in[i]] = i;
  Index next = n;
  for (Index j = 0; j < m; ++j)
    if (new_of_out[j] < 0) new_of_out[j] = next++;
  TetMesh& mesh = result.mesh;
  mesh.V.resize(m, 3);
  for (Index j = 0; j < m; ++j) mesh.V.row(new_of_out[j]) = raw.V.row(j);
  mesh.V.topRows(n) = surf.V;  // exact input coordinates
  mesh.T.resize(raw.T.rows(), 4);
  for (Index t = 0; t < raw.T.rows(); ++t)
    for (int k = 0; k < 4; ++k) mesh.T(t, k) = new_of_out[raw.T(t, k)];
  const VectorXd vol = tet_signed_volumes(mesh.V, mesh.T);
  for (Index t = 0; t < mesh.T.rows(); ++t)
    if (vol(t) < 0) {
      std::swap(mesh.T(t, 2), mesh.T(t, 3));
      ++result.flipped_tets;
    }
  validate(mesh, "tetgen output");

  // The boundary must be the input surface: same triangles (as vertex sets), no Steiner point.
  std::vector<Index> surf_to_tet;
  const SurfaceMesh b = boundary_surface(mesh, &surf_to_tet);
  std::vector<std::array<Index, 3>> want, got;
  for (Index f = 0; f < surf.F.rows(); ++f) {
    std::array<Index, 3> a = {surf.F(f, 0), surf.F(f, 1), surf.F(f, 2)};
    std::sort(a.begin(), a.end());
    want.push_back(a);
  }
  for (Index f = 0; f < b.F.rows(); ++f) {
    std::array<Index, 3> a = {surf_to_tet[b.F(f, 0)], surf_to_tet[b.F(f, 1)],
                              surf_to_tet[b.F(f, 2)]};
    std::sort(a.begin(), a.end());
    got.push_back(a);
  }
  std::sort(want.begin(), want.end());
  std::sort(got.begin(), got.end());
  if (want != got)
    throw InputError("tetrahedralize: tetgen's boundary (" + std::to_string(got.size()) +
                     " triangles) is not the input surface (" + std::to_string(want.size()) +
                     " triangles); the surface was not preserved" + context);

  if (options.split_spanning_edges) result.split = split_boundary_spanning_edges(mesh);
  result.surface_vertices = n;
  result.steiner_vertices = mesh.num_vertices() - n;
  result.seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return result;
}

}  // namespace brenier
