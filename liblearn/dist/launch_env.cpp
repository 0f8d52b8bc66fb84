#include "liblearn/dist/launch_env.hpp"

#include <cstdlib>

#include "libdata/core/error.hpp"

namespace timclr::learn::dist {

std::optional<std::string> process_env(const std::string& name) {
  const char* v = std::getenv(name.c_str());
  if (v == nullptr || *v == '\0') return std::nullopt;
  return std::string(v);
}

namespace {

int to_int(const std::string& text, const std::string& what) {
  std::size_t used = 0;
  int value = 0;
  try {
    value = std::stoi(text, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used == 0 || used != text.size()) throw DataError(what + "=" + text + ": not an integer");
  return value;
}

void split_master(const std::string& master, LaunchEnv& out) {
  const auto colon = master.rfind(':');
  if (colon == std::string::npos || colon == 0 || colon + 1 == master.size())
    throw DataError("--master " + master + ": expected HOST:PORT");
  out.master_addr = master.substr(0, colon);
  out.master_port = to_int(master.substr(colon + 1), "--master port");
}

}  // namespace

std::string first_slurm_host(const std::string& nodelist) {
  // Hosts are separated by commas outside brackets; a bracket holds ranges and single numbers.
  std::string first;
  int depth = 0;
  for (const char ch : nodelist) {
    if (ch == '[') ++depth;
    if (ch == ']') --depth;
    if (ch == ',' && depth == 0) break;
    first += ch;
  }
  const auto open = first.find('[');
  if (open == std::string::npos) return first;
  const auto close = first.find(']', open);
  if (close == std::string::npos) throw DataError("SLURM_JOB_NODELIST=" + nodelist + ": unbalanced brackets");
  std::string inside = first.substr(open + 1, close - open - 1);
  inside = inside.substr(0, inside.find(','));
  inside = inside.substr(0, inside.find('-'));
  return first.substr(0, open) + inside + first.substr(close + 1);
}

LaunchEnv read_launch_env(const LaunchFlags& flags, const Getenv& env) {
  LaunchEnv out;
  const auto get_int = [&](const std::string& name) -> std::optional<int> {
    const auto v = env(name);
    if (!v) return std::nullopt;
    return to_int(*v, name);
  };
  if (env("RANK") || env("WORLD_SIZE")) {
    if (!env("RANK") || !env("WORLD_SIZE"))
      throw DataError("torchrun variables: RANK and WORLD_SIZE must be set together");
    out.source = "torchrun variables";
    out.rank = *get_int("RANK");
    out.world_size = *get_int("WORLD_SIZE");
    out.local_rank = get_int("LOCAL_RANK").value_or(0);
    out.master_addr = env("MASTER_ADDR").value_or("127.0.0.1");
    out.master_port = get_int("MASTER_PORT").value_or(29500);
  } else if (env("SLURM_PROCID") && env("SLURM_NTASKS")) {
    out.source = "Slurm variables";
    out.rank = *get_int("SLURM_PROCID");
    out.world_size = *get_int("SLURM_NTASKS");
    out.local_rank = get_int("SLURM_LOCALID").value_or(0);
    if (const auto addr = env("MASTER_ADDR")) {
      out.master_addr = *addr;
    } else if (const auto nodes = env("SLURM_JOB_NODELIST")) {
      out.master_addr = first_slurm_host(*nodes);
    } else if (out.world_size > 1) {
      throw DataError("Slurm variables: neither MASTER_ADDR nor SLURM_JOB_NODELIST is set");
    }
    out.master_port = get_int("MASTER_PORT").value_or(29500);
  }
  if (flags.rank || flags.world_size || !flags.master.empty()) out.source = "flags";
  if (flags.rank) out.rank = *flags.rank;
  if (flags.world_size) out.world_size = *flags.world_size;
  if (flags.local_rank) out.local_rank = *flags.local_rank;
  if (!flags.master.empty()) split_master(flags.master, out);
  if (out.world_size < 1) throw DataError(out.source + ": world size " + std::to_string(out.world_size) + " < 1");
  if (out.rank < 0 || out.rank >= out.world_size)
    throw DataError(out.source + ": rank " + std::to_string(out.rank) + " is outside world size " +
                    std::to_string(out.world_size));
  if (out.local_rank < 0)
    throw DataError(out.source + ": local rank " + std::to_string(out.local_rank) + " is negative");
  if (out.master_port < 1 || out.master_port > 65535)
    throw DataError(out.source + ": master port " + std::to_string(out.master_port) + " is not a TCP port");
  if (!(flags.timeout_s > 0) || !(flags.timeout_s <= 7 * 86400.0))
    throw DataError("--dist-timeout " + std::to_string(flags.timeout_s) +
                    ": expected seconds above 0 and at most a week (604800)");
  out.timeout = std::chrono::milliseconds(static_cast<long long>(flags.timeout_s * 1000));
  if (flags.backend != "auto" && flags.backend != "gloo" && flags.backend != "nccl")
    throw DataError("--dist-backend " + flags.backend + ": expected auto, gloo or nccl");
  out.backend = flags.backend;
  return out;
}

RankDevice rank_device(const std::string& device, int local_rank, int cuda_devices) {
  if (device == "cpu") return {};
  if (device != "cuda") throw DataError("unknown --device '" + device + "' (expected cpu or cuda)");
  if (cuda_devices < 1)
    throw DataError("--device cuda: the linked libtorch has no CUDA or no GPU is visible (timclr learn info)");
  if (cuda_devices == 1) return {true, 0};
  if (local_rank >= cuda_devices)
    throw DataError("--device cuda: local rank " + std::to_string(local_rank) + " has no GPU of its own (" +
                    std::to_string(cuda_devices) +
                    " visible): start at most that many ranks per node, or give each rank one GPU "
                    "(CUDA_VISIBLE_DEVICES, Slurm's --gpus-per-task=1)");
  return {true, local_rank};
}

}  // namespace timclr::learn::dist
