// Times Pinocchio's rigid-body algorithms on the serial chain of a URDF that
// leads to a given frame, with the same states and timing scheme as
// `impedance bench dynamics --json`, and prints the medians as JSON.
//
// Usage: bench URDF EE_FRAME

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <exception>
#include <stdexcept>
#include <string>
#include <vector>

#include <pinocchio/algorithm/aba.hpp>
#include <pinocchio/algorithm/compute-all-terms.hpp>
#include <pinocchio/algorithm/crba.hpp>
#include <pinocchio/algorithm/frames.hpp>
#include <pinocchio/algorithm/joint-configuration.hpp>
#include <pinocchio/algorithm/kinematics.hpp>
#include <pinocchio/algorithm/model.hpp>
#include <pinocchio/algorithm/rnea.hpp>
#include <pinocchio/multibody.hpp>
#include <pinocchio/parsers/urdf.hpp>

namespace pin = pinocchio;
using Vec = Eigen::VectorXd;
// Vectors are passed as Eigen::Ref, the argument type of the algorithms that
// libpinocchio_default instantiates.
using CRef = Eigen::Ref<const Vec>;
using Clock = std::chrono::steady_clock;

namespace {

// Number of random states the calls cycle through.
constexpr std::size_t kStates = 64;
// Seed of the state generator (same as the Rust bench).
constexpr std::uint64_t kSeed = 20240601;

// Keeps the compiler from discarding a result or hoisting work out of a loop.
template <class T>
inline void keep(const T &value) {
  asm volatile("" : : "r"(&value) : "memory");
}

// SplitMix64, bit-for-bit the generator of the Rust bench.
struct SplitMix {
  std::uint64_t s;
  double uniform() {
    s += 0x9E3779B97F4A7C15ull;
    std::uint64_t z = s;
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    z ^= z >> 31;
    return double(z >> 11) / double(std::uint64_t(1) << 53);
  }
  double range(double lo, double hi) { return lo + (hi - lo) * uniform(); }
};

struct State {
  Vec q, v, a;
};

bool finite_limit(double x) { return std::isfinite(x) && std::abs(x) < 1e10; }

// Random states within the joint limits (±π, or ±0.5 m for a prismatic
// joint, where a limit is missing), velocities in ±1.5, accelerations in ±3.
// Draw order per state: every q, then every v, then every a.
std::vector<State> random_states(const pin::Model &model) {
  SplitMix rng{kSeed};
  std::vector<State> states;
  for (std::size_t n = 0; n < kStates; ++n) {
    State s{pin::neutral(model), Vec::Zero(model.nv), Vec::Zero(model.nv)};
    for (pin::JointIndex j = 1; j < pin::JointIndex(model.njoints); ++j) {
      const auto &jm = model.joints[j];
      const std::string kind = jm.shortname();
      const int iq = jm.idx_q();
      if (jm.nq() == 1 && jm.nv() == 1) {
        const bool prismatic = kind.find("Prismatic") != std::string::npos;
        const double span = prismatic ? 0.5 : M_PI;
        const double lo = model.lowerPositionLimit[iq];
        const double hi = model.upperPositionLimit[iq];
        s.q[iq] = rng.range(finite_limit(lo) ? lo : -span, finite_limit(hi) ? hi : span);
      } else if (jm.nq() == 2 && jm.nv() == 1) {
        // Continuous joint, stored as (cos, sin).
        const double th = rng.range(-M_PI, M_PI);
        s.q[iq] = std::cos(th);
        s.q[iq + 1] = std::sin(th);
      } else {
        throw std::runtime_error("unsupported joint type " + kind);
      }
    }
    for (int i = 0; i < model.nv; ++i) s.v[i] = rng.range(-1.5, 1.5);
    for (int i = 0; i < model.nv; ++i) s.a[i] = rng.range(-3.0, 3.0);
    states.push_back(std::move(s));
  }
  return states;
}

// Median over 41 batches of about 0.2 ms (after a 20 ms warm-up that sizes
// the batch) of the time per call of f(k), in ns.
template <class F>
double median_ns(F &&f) {
  const auto t0 = Clock::now();
  std::size_t calls = 0;
  while (Clock::now() - t0 < std::chrono::milliseconds(20)) {
    f(calls % kStates);
    ++calls;
  }
  const double per_call =
      std::chrono::duration<double, std::nano>(Clock::now() - t0).count() / double(calls);
  const std::size_t batch =
      std::clamp<std::size_t>(std::size_t(200000.0 / per_call), kStates, std::size_t(1) << 22);
  std::vector<double> samples;
  for (std::size_t r = 0; r < 41; ++r) {
    const auto t = Clock::now();
    for (std::size_t k = 0; k < batch; ++k) f((r * batch + k) % kStates);
    samples.push_back(std::chrono::duration<double, std::nano>(Clock::now() - t).count() /
                      double(batch));
  }
  std::sort(samples.begin(), samples.end());
  return samples[samples.size() / 2];
}

// The model restricted to the joints between the root and `frame`: every
// other joint is locked at its neutral (zero) position.
pin::Model chain_model(const pin::Model &full, const std::string &frame) {
  if (!full.existFrame(frame)) throw std::runtime_error("no frame named " + frame);
  std::vector<bool> on_chain(full.njoints, false);
  for (pin::JointIndex j = full.frames[full.getFrameId(frame)].parentJoint; j != 0;
       j = full.parents[j])
    on_chain[j] = true;
  std::vector<pin::JointIndex> locked;
  for (pin::JointIndex j = 1; j < pin::JointIndex(full.njoints); ++j)
    if (!on_chain[j]) locked.push_back(j);
  if (locked.empty()) return full;
  return pin::buildReducedModel(full, locked, pin::neutral(full));
}

std::string json_escape(const std::string &s) {
  std::string out;
  for (char c : s) {
    if (c == '"' || c == '\\') out += '\\';
    out += c;
  }
  return out;
}

}  // namespace

int main(int argc, char **argv) {
  if (argc != 3) {
    std::fprintf(stderr, "usage: %s URDF EE_FRAME\n", argv[0]);
    return 2;
  }
  try {
    pin::Model full;
    pin::urdf::buildModel(argv[1], full);
    const std::string ee = argv[2];
    const pin::Model model = chain_model(full, ee);
    pin::Data data(model);
    const pin::FrameIndex fid = model.getFrameId(ee);
    const std::vector<State> st = random_states(model);

    std::vector<Vec> tau;
    for (const State &s : st) tau.push_back(pin::computeGeneralizedGravity(model, data, CRef(s.q)));
    const Vec zero = Vec::Zero(model.nv);
    pin::Data::Matrix6x J = pin::Data::Matrix6x::Zero(6, model.nv);

    std::vector<std::pair<std::string, double>> ns;
    std::vector<std::pair<std::string, double>> world;

    ns.emplace_back("fk", median_ns([&](std::size_t k) {
      pin::forwardKinematics(model, data, CRef(st[k].q));
      keep(pin::updateFramePlacement(model, data, fid));
    }));
    ns.emplace_back("jacobian", median_ns([&](std::size_t k) {
      pin::computeFrameJacobian(model, data, st[k].q, fid, pin::LOCAL_WORLD_ALIGNED, J);
      keep(*J.data());
    }));
    ns.emplace_back("jdot_qd", median_ns([&](std::size_t k) {
      pin::forwardKinematics(model, data, CRef(st[k].q), CRef(st[k].v), CRef(zero));
      keep(pin::getFrameClassicalAcceleration(model, data, fid, pin::LOCAL_WORLD_ALIGNED));
    }));
    ns.emplace_back("rnea", median_ns([&](std::size_t k) {
      keep(*pin::rnea(model, data, CRef(st[k].q), CRef(st[k].v), CRef(st[k].a)).data());
    }));
    ns.emplace_back("gravity", median_ns([&](std::size_t k) {
      keep(*pin::computeGeneralizedGravity(model, data, CRef(st[k].q)).data());
    }));
    ns.emplace_back("nle", median_ns([&](std::size_t k) {
      keep(*pin::nonLinearEffects(model, data, CRef(st[k].q), CRef(st[k].v)).data());
    }));
    // Default convention (LOCAL); only the upper triangle of M is filled.
    ns.emplace_back("crba", median_ns([&](std::size_t k) {
      keep(*pin::crba(model, data, CRef(st[k].q)).data());
    }));
    world.emplace_back("crba", median_ns([&](std::size_t k) {
      keep(*pin::crba(model, data, CRef(st[k].q), pin::Convention::WORLD).data());
    }));
    ns.emplace_back("coriolis", median_ns([&](std::size_t k) {
      keep(*pin::computeCoriolisMatrix(model, data, CRef(st[k].q), CRef(st[k].v)).data());
    }));
    // Default convention (LOCAL).
    ns.emplace_back("forward_dynamics", median_ns([&](std::size_t k) {
      keep(*pin::aba(model, data, CRef(st[k].q), CRef(st[k].v), CRef(tau[k])).data());
    }));
    world.emplace_back("forward_dynamics", median_ns([&](std::size_t k) {
      keep(*pin::aba(model, data, CRef(st[k].q), CRef(st[k].v), CRef(tau[k]), pin::Convention::WORLD).data());
    }));
    ns.emplace_back("all_terms", median_ns([&](std::size_t k) {
      pin::computeAllTerms(model, data, CRef(st[k].q), CRef(st[k].v));
      keep(data);
    }));

    auto print_map = [](const std::vector<std::pair<std::string, double>> &m) {
      std::printf("{");
      for (std::size_t i = 0; i < m.size(); ++i)
        std::printf("%s\"%s\": %.1f", i ? ", " : "", m[i].first.c_str(),
                    std::round(m[i].second * 10.0) / 10.0);
      std::printf("}");
    };
#ifdef PINOCCHIO_ENABLE_TEMPLATE_INSTANTIATION
    const char *build = "linked";
#else
    const char *build = "header-only";
#endif
    std::printf("{\"robot\": \"%s\", \"dof\": %d, \"pinocchio\": \"%s\", \"build\": \"%s\", \"ns\": ",
                json_escape(model.name).c_str(), model.nv, PINOCCHIO_VERSION, build);
    print_map(ns);
    std::printf(", \"ns_world_convention\": ");
    print_map(world);
    std::printf("}\n");
  } catch (const std::exception &e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 1;
  }
  return 0;
}
