// DEM2D-BED-4k (../shared/bench/dem2d-bed-4k/README.md): the DEM kernel on a sheared bed of 4000
// 2D disks over 200 frozen ones, with the benchmark's contact law (k_n = 2e5, e_n = 0.9 for every
// pair, Cundall-Strack k_t = 2/7 k_n, mu = 0.5), gravity g = 1, the plug-flow drive
// F = gam (U e_x - v) above y = 17, dt = 1e-4. Protocol: load bed_initial.csv, 2000 untimed
// warm-up steps, then time 20000 steps; prints particle-steps per second and peak RSS.
//
// Usage: dem2d_bed_benchmark BED_INITIAL.csv [--threads N] [--steps N] [--warmup N]
// A benchmark, never a test: it prints figures and exits 0 (1 on unreadable input).
#include <sys/resource.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "sim/dem_system.h"

int main(int argc, char** argv) {
  using namespace splash::sim;
  if (argc < 2) {
    std::fprintf(stderr, "usage: %s BED_INITIAL.csv [--threads N] [--steps N] [--warmup N]\n",
                 argv[0]);
    return 2;
  }
  int threads = 1;
  long steps = 20000, warmup = 2000;
  double skin = 0.2;
  for (int a = 2; a + 1 < argc; a += 2) {
    const std::string k = argv[a];
    if (k == "--threads") threads = std::atoi(argv[a + 1]);
    if (k == "--steps") steps = std::atol(argv[a + 1]);
    if (k == "--warmup") warmup = std::atol(argv[a + 1]);
    if (k == "--skin") skin = std::atof(argv[a + 1]);
  }
  std::ifstream in(argv[1]);
  if (!in) {
    std::fprintf(stderr, "%s: cannot open\n", argv[1]);
    return 1;
  }
  std::string line;
  std::getline(in, line);  // header: id,type,diameter,mass,x,y,vx,vy,omega_z
  std::vector<Particle> ps;
  int lineno = 1;
  while (std::getline(in, line)) {
    ++lineno;
    if (line.empty()) continue;
    std::stringstream ss(line);
    std::string f[9];
    for (auto& s : f) std::getline(ss, s, ',');
    try {
      Particle p;
      p.fixed = std::stoi(f[1]) == 2;
      p.d = std::stod(f[2]);
      p.x = std::stod(f[4]);
      p.z = std::stod(f[5]);
      p.vx = std::stod(f[6]);
      p.vz = std::stod(f[7]);
      p.omega = -std::stod(f[8]);  // LAMMPS omega_z is counter-clockwise; ours is clockwise
      ps.push_back(p);
    } catch (const std::exception&) {
      std::fprintf(stderr, "%s:%d: malformed row\n", argv[1], lineno);
      return 1;
    }
  }
  DemOptions o;
  o.length_x = 200;
  o.g_reduced = 1.0;
  o.shape = BodyShape::kDisk;
  o.dt = 1e-4;
  o.skin = skin;
  o.threads = threads;
  o.contact.k_n = 2e5;
  o.contact.nu_n = 0;
  o.contact.damping_alpha = 0.0670369;
  o.contact.tangential = TangentialLaw::kCundallStrack;
  o.contact.k_t = 2.0 / 7.0 * 2e5;
  o.contact.mu = 0.5;
  o.max_overlap = 0.2;
  auto sys = DemSystem::Create(ps, o);
  if (!sys) {
    std::fprintf(stderr, "%s\n", sys.error().message.c_str());
    return 1;
  }
  sys->set_body_force([](size_t, const Particle& p, Vec2* f) {
    *f = p.z <= 17.0 ? Vec2{} : Vec2{1.0 * (3.0 - p.vx), -1.0 * p.vz};
  });
  if (auto st = sys->Run(warmup); !st) {
    std::fprintf(stderr, "%s\n", st.error().message.c_str());
    return 1;
  }
  const long rebuilds0 = sys->neighbour_rebuilds();
  const auto t0 = std::chrono::steady_clock::now();
  if (auto st = sys->Run(steps); !st) {
    std::fprintf(stderr, "%s\n", st.error().message.c_str());
    return 1;
  }
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  double vx = 0, ymax = 0;
  int mobile = 0;
  for (const Particle& p : sys->particles()) {
    if (p.fixed) continue;
    vx += p.vx;
    ymax = std::max(ymax, p.z);
    ++mobile;
  }
  rusage ru{};
  getrusage(RUSAGE_SELF, &ru);
  std::printf(
      "particles %zu threads %d steps %ld wall_s %.3f particle_steps_per_s %.4g rebuilds %ld "
      "mean_vx %.4f ymax %.3f pairs %zu peak_rss_mb %.1f\n",
      ps.size(), threads, steps, wall, ps.size() * static_cast<double>(steps) / wall,
      sys->neighbour_rebuilds() - rebuilds0, vx / mobile, ymax, sys->num_pairs(),
      ru.ru_maxrss / 1024.0);
  return 0;
}
