// The one table of the contrastive learners (stage 1). Adding one = a file learners/<name>.cpp
// defining <name>_learner() + one declaration and one row here. The detector (stage 2) is not a
// learner: its options are detect/myolov4.hpp's detector_options().
#include "liblearn/learners/learner.hpp"

namespace timclr::learn {

LearnerInfo timclr_learner();
LearnerInfo mocov3_learner();
LearnerInfo simclr_learner();
LearnerInfo barlowtwins_learner();

const std::vector<LearnerInfo>& learners() {
  static const std::vector<LearnerInfo> table = {
      timclr_learner(),
      mocov3_learner(),
      simclr_learner(),
      barlowtwins_learner(),
  };
  return table;
}

}  // namespace timclr::learn
