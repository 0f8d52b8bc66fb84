// The learner's process policy on a shared machine: the OpenMP wait policy the learner verbs run
// with (tools/omp_wait.hpp) and the note on a busy machine (liblearn/core/runtime.hpp).
#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include "liblearn/core/runtime.hpp"
#include "support/test_support.hpp"

namespace timclr::learn {
namespace {

using test::exits_saying;
using test::run_command;

TEST(Runtime, TheBusyMachineNoteComesWhenOtherWorkHoldsTheCores) {
  EXPECT_EQ(busy_cores_note(0.1, 2, 2), "");  // quiet
  EXPECT_EQ(busy_cores_note(5.0, 2, 1), "");  // one thread waits on no other
  EXPECT_EQ(busy_cores_note(1.4, 4, 2), "");  // enough free cores
  const auto note = busy_cores_note(1.0, 2, 2);
  EXPECT_NE(note.find("load average 1.0 on 2 cores"), std::string::npos) << note;
  EXPECT_NE(note.find("these 2 threads share what is left"), std::string::npos) << note;
  EXPECT_NE(busy_cores_note(5.2, 16, 16).find("5.2 on 16 cores"), std::string::npos);
}

// The environment of the command, with none of the variables that choose the policy.
std::string clean_env() {
  return "env -u OMP_WAIT_POLICY -u GOMP_SPINCOUNT -u TIMCLR_OMP_WAIT -u TIMCLR_OMP_WAIT_SET ";
}

TEST(Runtime, LearnerVerbsRunWithAPassiveWaitPolicyUnlessTheUserChose) {
  const std::string timclr = TIMCLR_BINARY;
  const std::string learn = (std::filesystem::path(timclr).parent_path() / "timclr-learn").string();
  EXPECT_TRUE(exits_saying(run_command(clean_env() + timclr + " learn info"), 0,
                           {"OpenMP wait policy PASSIVE (set by timclr"}));
  // timclr-learn started directly runs again once with the policy (libgomp read it at load).
  EXPECT_TRUE(
      exits_saying(run_command(clean_env() + learn + " learn info"), 0, {"OpenMP wait policy PASSIVE (set by timclr"}));
  EXPECT_TRUE(exits_saying(run_command(clean_env() + "OMP_WAIT_POLICY=ACTIVE " + timclr + " learn info"), 0,
                           {"as the environment sets it (OMP_WAIT_POLICY=ACTIVE)"}));
  EXPECT_TRUE(exits_saying(run_command(clean_env() + "GOMP_SPINCOUNT=1000 " + timclr + " learn info"), 0,
                           {"as the environment sets it (GOMP_SPINCOUNT=1000)"}));
  EXPECT_TRUE(exits_saying(run_command(clean_env() + "TIMCLR_OMP_WAIT=default " + learn + " learn info"), 0,
                           {"libgomp default, spin then sleep (TIMCLR_OMP_WAIT=default)"}));
}

}  // namespace
}  // namespace timclr::learn
