// torch.save files as every --init flag, pretrain export's readers and finetune --init read them
// (liblearn/io): the zip directory, the pickle interpreter and the tensor records, through
// read_state_dict and read_tensor_tree.
#include "liblearn/io/state_dict.hpp"
#include "tests/fuzz/fuzz_support.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace timclr;
  fuzz::fresh_scratch();
  const auto file = fuzz::put("weights.pt", fuzz::text(data, size));
  fuzz::refuses_or_reads([&] { learn::read_state_dict(file); });
  fuzz::refuses_or_reads([&] { learn::read_tensor_tree(file); });
  return 0;
}
