#pragma once
// The OpenMP wait policy of the learner verbs, chosen before libtorch's thread pool exists.
//
// libgomp (libtorch's OpenMP on Debian) reads OMP_WAIT_POLICY and GOMP_SPINCOUNT once, when it is
// loaded, and by default a worker spins for about 300 000 iterations before it sleeps. On a
// machine whose cores other work holds, the spinning workers take the CPU from the thread that
// has the work: a MYOLOv4 forward at 416 px with one CPU-bound process beside it took 3.6x its
// quiet time at 2 threads (README, "Threads on a busy machine"). A passive policy (sleep at once)
// costs a little when the machine is quiet and holds up when it is not, so the learner verbs run
// with OMP_WAIT_POLICY=PASSIVE unless the user chose: OMP_WAIT_POLICY or GOMP_SPINCOUNT set, or
// TIMCLR_OMP_WAIT=default (libgomp's own default). Since the variable is read at load time it is
// set in the environment of the exec that starts timclr-learn (timclr's dispatch), or timclr-learn
// started directly re-executes itself once with it.
#include <string>

namespace timclr::cli {

// True when the environment leaves the policy to timclr (none of the variables above is set).
bool omp_wait_policy_is_ours();

// Sets OMP_WAIT_POLICY=PASSIVE and TIMCLR_OMP_WAIT_SET=1 (the record that timclr chose it) when
// omp_wait_policy_is_ours(); returns whether it did.
bool choose_omp_wait_policy();

// What is in force, in words, for `learn info`: "PASSIVE (set by timclr; ...)", "as the
// environment sets it (OMP_WAIT_POLICY=ACTIVE)", "libgomp default (TIMCLR_OMP_WAIT=default)".
std::string omp_wait_policy_description();

}  // namespace timclr::cli
