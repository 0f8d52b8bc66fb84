// The one table of learners. Adding one = a file learners/<name>.cpp defining <name>_learner()
// + one declaration and one row here.
#include "liblearn/learners/learner.hpp"

namespace timclr::learn {

LearnerInfo timclr_learner();
LearnerInfo mocov3_learner();
LearnerInfo simclr_learner();
LearnerInfo barlowtwins_learner();
// detect/myolov4.cpp: stage 2, with a null factory: `timclr finetune` trains it, and its row
// declares the model options finetune_options() takes.
LearnerInfo myolov4_learner();

const std::vector<LearnerInfo>& learners() {
  static const std::vector<LearnerInfo> table = {
      timclr_learner(), mocov3_learner(), simclr_learner(), barlowtwins_learner(), myolov4_learner(),
  };
  return table;
}

}  // namespace timclr::learn
