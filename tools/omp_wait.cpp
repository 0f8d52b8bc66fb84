#include "tools/omp_wait.hpp"

#include <cstdlib>
#include <cstring>

namespace timclr::cli {

namespace {

const char* env(const char* name) { return std::getenv(name); }

}  // namespace

bool omp_wait_policy_is_ours() {
  const char* choice = env("TIMCLR_OMP_WAIT");
  if (choice && !std::strcmp(choice, "default")) return false;
  return env("OMP_WAIT_POLICY") == nullptr && env("GOMP_SPINCOUNT") == nullptr;
}

bool choose_omp_wait_policy() {
  if (!omp_wait_policy_is_ours()) return false;
  setenv("OMP_WAIT_POLICY", "PASSIVE", 1);
  setenv("TIMCLR_OMP_WAIT_SET", "1", 1);
  return true;
}

std::string omp_wait_policy_description() {
  const char* policy = env("OMP_WAIT_POLICY");
  const char* spin = env("GOMP_SPINCOUNT");
  const char* ours = env("TIMCLR_OMP_WAIT_SET");
  if (policy && ours && !std::strcmp(ours, "1") && !std::strcmp(policy, "PASSIVE"))
    return "PASSIVE (set by timclr; OMP_WAIT_POLICY, GOMP_SPINCOUNT or TIMCLR_OMP_WAIT=default choose otherwise)";
  if (policy || spin) {
    std::string s = "as the environment sets it (";
    if (policy) s += std::string("OMP_WAIT_POLICY=") + policy;
    if (policy && spin) s += ", ";
    if (spin) s += std::string("GOMP_SPINCOUNT=") + spin;
    return s + ")";
  }
  const char* choice = env("TIMCLR_OMP_WAIT");
  if (choice && !std::strcmp(choice, "default")) return "libgomp default, spin then sleep (TIMCLR_OMP_WAIT=default)";
  return "libgomp default, spin then sleep (not started through timclr)";
}

}  // namespace timclr::cli
