#include "liblearn/dist/group.hpp"

#include <stdlib.h>

#include <atomic>
#include <condition_variable>
#include <mutex>
#include <sstream>
#include <thread>
#include <type_traits>

#include "libdata/core/error.hpp"

#ifdef TIMCLR_HAVE_GLOO
#ifndef USE_C10D_GLOO
#define USE_C10D_GLOO
#endif
#include <torch/csrc/distributed/c10d/ProcessGroupGloo.hpp>
#endif
#ifdef TIMCLR_HAVE_NCCL
#ifndef USE_C10D_NCCL
#define USE_C10D_NCCL
#endif
#include <torch/csrc/distributed/c10d/ProcessGroupNCCL.hpp>
#endif
#include <torch/version.h>
#include <torch/csrc/distributed/c10d/TCPStore.hpp>

// libtorch 2.4 changed two defaults this file pins: the store's libuv server, and a warning at
// exit from every NCCL group that was not shut down.
#if TORCH_VERSION_MAJOR > 2 || (TORCH_VERSION_MAJOR == 2 && TORCH_VERSION_MINOR >= 4)
#define TIMCLR_TORCH_2_4 1
#else
#define TIMCLR_TORCH_2_4 0
#endif

namespace timclr::learn::dist {

namespace {

std::atomic<Group*> g_current{nullptr};
std::atomic<bool> g_sync_bn{true};

constexpr auto kBeat = std::chrono::milliseconds(500);
std::string beat_key(int rank) { return "timclr/heartbeat/" + std::to_string(rank); }

std::string first_line(const std::string& text) {
  auto line = text.substr(0, text.find('\n'));
  if (line.size() > 240) line = line.substr(0, 240) + "...";
  return line;
}

// The store's options for this job: the master's port, no waiting for workers in the
// constructor (the rendezvous counts them itself), `timeout` per operation.
c10d::TCPStoreOptions store_options(const LaunchEnv& env, bool server, std::chrono::milliseconds timeout) {
  c10d::TCPStoreOptions o;
  o.port = static_cast<std::uint16_t>(env.master_port);
  o.isServer = server;
  o.numWorkers = static_cast<std::size_t>(env.world_size);
  o.waitWorkers = false;
  o.timeout = timeout;
#if TIMCLR_TORCH_2_4
  o.useLibUV = false;  // the classic server, as in 1.13: the one the heartbeat and timeouts were tested on
#endif
  return o;
}

c10::intrusive_ptr<c10d::TCPStore> store_client(const LaunchEnv& env, std::chrono::milliseconds timeout) {
  return c10::make_intrusive<c10d::TCPStore>(env.master_addr, store_options(env, false, timeout));
}

// Bumps this rank's counter in the store twice a second until destroyed; its own connection, so
// that it never interleaves with the rendezvous traffic of the process group.
class Heartbeat {
 public:
  Heartbeat(const LaunchEnv& env) : rank_(env.rank) {
    client_ = store_client(env, env.timeout);
    client_->add(beat_key(rank_), 1);
    thread_ = std::thread([this] {
      std::unique_lock<std::mutex> lock(mutex_);
      while (!stop_) {
        cv_.wait_for(lock, kBeat, [this] { return stop_; });
        if (stop_) break;
        try {
          client_->add(beat_key(rank_), 1);
        } catch (const std::exception&) {
          break;  // the store (rank 0) is gone; the next collective reports it
        }
      }
    });
  }
  ~Heartbeat() {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      stop_ = true;
    }
    cv_.notify_all();
    thread_.join();
  }
  Heartbeat(const Heartbeat&) = delete;
  Heartbeat& operator=(const Heartbeat&) = delete;

 private:
  int rank_;
  c10::intrusive_ptr<c10d::TCPStore> client_;
  std::mutex mutex_;
  std::condition_variable cv_;
  bool stop_ = false;
  std::thread thread_;
};

// The ranks whose heartbeat stopped, as a sentence, after a collective failed with `error`.
std::string diagnose(const LaunchEnv& env, const std::string& what, const std::string& error) {
  std::ostringstream out;
  out << "distributed: rank " << env.rank << " of " << env.world_size << ": " << what << " failed: ";
  std::vector<int> stale;
  try {
    auto client = store_client(env, std::chrono::seconds(3));
    std::vector<std::int64_t> before(static_cast<std::size_t>(env.world_size));
    for (int r = 0; r < env.world_size; ++r) before[static_cast<std::size_t>(r)] = client->add(beat_key(r), 0);
    std::this_thread::sleep_for(3 * kBeat);
    for (int r = 0; r < env.world_size; ++r)
      if (r != env.rank && client->add(beat_key(r), 0) == before[static_cast<std::size_t>(r)]) stale.push_back(r);
    if (stale.empty()) {
      out << "every other rank is still alive (a rank left early or called another collective?)";
    } else {
      out << (stale.size() == 1 ? "rank " : "ranks ");
      for (std::size_t i = 0; i < stale.size(); ++i) out << (i ? ", " : "") << stale[i];
      out << (stale.size() == 1 ? " has" : " have") << " stopped (no heartbeat for "
          << std::chrono::duration<double>(3 * kBeat).count() << " s: killed, crashed or hung)";
    }
  } catch (const std::exception&) {
    out << "rank 0 has stopped (its store at " << env.master_addr << ":" << env.master_port << " is unreachable)";
  }
  out << "; c10d: " << first_line(error);
  return out.str();
}

template <class PG>
class C10dGroup;

template <class PG>
class C10dPending : public Pending {
 public:
  C10dPending(const C10dGroup<PG>& group, c10::intrusive_ptr<c10d::Work> work, std::string what)
      : group_(group), work_(std::move(work)), what_(std::move(what)) {}
  void wait() override;

 private:
  const C10dGroup<PG>& group_;
  c10::intrusive_ptr<c10d::Work> work_;
  std::string what_;
};

// The adapter: PG is c10d::ProcessGroupGloo or ProcessGroupNCCL, whose collective methods have
// the same signatures in 1.13 (ProcessGroup) and 2.x (Backend).
template <class PG>
class C10dGroup : public Group {
 public:
  C10dGroup(LaunchEnv env, c10::intrusive_ptr<c10d::TCPStore> store, c10::intrusive_ptr<PG> pg, std::string name)
      : env_(std::move(env)), store_(std::move(store)), pg_(std::move(pg)), name_(std::move(name)), beat_(env_) {}
  ~C10dGroup() override {
#if TIMCLR_TORCH_2_4 && defined(TIMCLR_HAVE_NCCL)
    if constexpr (std::is_same_v<PG, c10d::ProcessGroupNCCL>) {
      try {
        pg_->shutdown();
      } catch (const std::exception&) {  // a failed group: the failure was already reported
      }
    }
#endif
  }
  int rank() const override { return env_.rank; }
  int world_size() const override { return env_.world_size; }
  std::string backend() const override { return name_; }
  std::uint64_t allreduce_bytes() const override { return bytes_; }

  std::unique_ptr<Pending> allreduce_sum_async(torch::Tensor& tensor, const std::string& what) override {
    std::vector<at::Tensor> ts{tensor};
    c10d::AllreduceOptions o;
    o.reduceOp = c10d::ReduceOp::SUM;
    bytes_ += static_cast<std::uint64_t>(tensor.numel() * tensor.element_size());
    return std::make_unique<C10dPending<PG>>(*this, guard(what, [&] { return pg_->allreduce(ts, o); }), what);
  }
  void broadcast(torch::Tensor& tensor, const std::string& what) override {
    std::vector<at::Tensor> ts{tensor};
    c10d::BroadcastOptions o;
    o.rootRank = 0;
    C10dPending<PG>(*this, guard(what, [&] { return pg_->broadcast(ts, o); }), what).wait();
  }
  torch::Tensor all_gather(const torch::Tensor& tensor, const std::string& what) override {
    std::vector<at::Tensor> in{tensor.contiguous()};
    std::vector<std::vector<at::Tensor>> out(1);
    for (int r = 0; r < env_.world_size; ++r) out[0].push_back(torch::empty_like(in[0]));
    C10dPending<PG>(*this, guard(what, [&] { return pg_->allgather(out, in); }), what).wait();
    return torch::cat(out[0], 0);
  }
  void barrier(const std::string& what) override {
    C10dPending<PG>(*this, guard(what, [&] { return pg_->barrier(c10d::BarrierOptions()); }), what).wait();
  }

  [[noreturn]] void fail(const std::string& what, const std::string& error) const {
    throw PeerFailure(diagnose(env_, what, error));
  }

 private:
  template <class F>
  c10::intrusive_ptr<c10d::Work> guard(const std::string& what, F&& start) {
    try {
      return start();
    } catch (const std::exception& e) {
      fail(what, e.what());
    }
  }

  LaunchEnv env_;
  c10::intrusive_ptr<c10d::TCPStore> store_;
  c10::intrusive_ptr<PG> pg_;
  std::string name_;
  Heartbeat beat_;
  std::atomic<std::uint64_t> bytes_{0};
};

template <class PG>
void C10dPending<PG>::wait() {
  try {
    work_->wait();
  } catch (const std::exception& e) {
    group_.fail(what_, e.what());
  }
}

[[noreturn]] void rendezvous_failed(const LaunchEnv& env, const std::string& error) {
  throw DataError("distributed: rank " + std::to_string(env.rank) + " of " + std::to_string(env.world_size) +
                  " could not meet the other ranks at " + env.master_addr + ":" + std::to_string(env.master_port) +
                  " (" + env.source + ") within --dist-timeout " +
                  std::to_string(std::chrono::duration_cast<std::chrono::seconds>(env.timeout).count()) +
                  " s (are all ranks started, with the same master?): " + first_line(error));
}

[[noreturn]] void port_in_use(const LaunchEnv& env) {
  throw DataError("distributed: rank 0 cannot listen on " + env.master_addr + ":" + std::to_string(env.master_port) +
                  " (" + env.source +
                  "): the port is in use (another job, or a rank of a run that did not stop?): pick another "
                  "MASTER_PORT or --master HOST:PORT");
}

// The store, then a count of the ranks that checked in, waited for under our own deadline, so
// that a lone rank fails at --dist-timeout (the store's own wait for workers took about twice
// that), a rank pointed at a job that already has all its ranks fails at once, and a port in
// use is named as such.
c10::intrusive_ptr<c10d::TCPStore> rendezvous(const LaunchEnv& env) {
  const auto deadline = std::chrono::steady_clock::now() + env.timeout;
  const auto o = store_options(env, env.rank == 0, env.timeout);
  c10::intrusive_ptr<c10d::TCPStore> store;
  try {
    store = c10::make_intrusive<c10d::TCPStore>(env.master_addr, o);
  } catch (const std::exception& e) {
    const std::string what = e.what();
    if (env.rank == 0 && (what.find("in use") != std::string::npos || what.find("EADDRINUSE") != std::string::npos))
      port_in_use(env);
    rendezvous_failed(env, what);
  }
  const std::string key = "timclr/rendezvous/arrived";
  try {
    const auto me = store->add(key, 1);
    if (me > env.world_size)
      throw DataError("distributed: rank " + std::to_string(env.rank) + " of " + std::to_string(env.world_size) +
                      " joined " + env.master_addr + ":" + std::to_string(env.master_port) +
                      ", where all ranks have already met (a job is running there): pick another MASTER_PORT");
    while (store->add(key, 0) < env.world_size) {
      if (std::chrono::steady_clock::now() >= deadline) {
        const auto arrived = store->add(key, 0);
        rendezvous_failed(env, std::to_string(arrived) + " of " + std::to_string(env.world_size) + " ranks arrived");
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
  } catch (const DataError&) {
    throw;
  } catch (const std::exception& e) {
    rendezvous_failed(env, e.what());
  }
  return store;
}

}  // namespace

std::shared_ptr<Group> join(const LaunchEnv& env, const torch::Device& device) {
  const bool nccl = env.backend == "nccl" || (env.backend == "auto" && device.is_cuda());
  if (nccl) {
#ifdef TIMCLR_HAVE_NCCL
    // Blocking wait, set before the group reads it: Work::wait then blocks the host until the
    // collective is done, failed or timed out, so a dead or hung rank reaches C10dPending::wait
    // and our diagnosis (by default NCCL only makes the stream wait and leaves failures to its
    // watchdog, which aborts the process), and host clocks time the all-reduce wait truly. The
    // variable was renamed in 2.2; a value the user set is kept.
    setenv("TORCH_NCCL_BLOCKING_WAIT", "1", 0);
    setenv("NCCL_BLOCKING_WAIT", "1", 0);
    auto store = rendezvous(env);
    auto o = c10d::ProcessGroupNCCL::Options::create();
    o->timeout = env.timeout;
    auto pg = c10::make_intrusive<c10d::ProcessGroupNCCL>(store, env.rank, env.world_size, o);
    return std::make_shared<C10dGroup<c10d::ProcessGroupNCCL>>(env, store, pg, "nccl");
#else
    throw DataError(
        "distributed: this timclr was built without NCCL (a libtorch with CUDA is needed): use "
        "--dist-backend gloo");
#endif
  }
#ifdef TIMCLR_HAVE_GLOO
  if (device.is_cuda())
    throw DataError(
        "distributed: the Gloo backend reduces CPU tensors here; use --dist-backend nccl with --device cuda");
  auto store = rendezvous(env);
  auto o = c10d::ProcessGroupGloo::Options::create(env.timeout);
  const bool loopback = env.master_addr == "127.0.0.1" || env.master_addr == "localhost";
  if (const auto ifname = process_env("GLOO_SOCKET_IFNAME"))
    o->devices.push_back(c10d::ProcessGroupGloo::createDeviceForInterface(*ifname));
  else if (loopback)
    o->devices.push_back(c10d::ProcessGroupGloo::createDeviceForHostname("127.0.0.1"));
  else
    o->devices.push_back(c10d::ProcessGroupGloo::createDefaultDevice());
  try {
    auto pg = c10::make_intrusive<c10d::ProcessGroupGloo>(store, env.rank, env.world_size, o);
    return std::make_shared<C10dGroup<c10d::ProcessGroupGloo>>(env, store, pg, "gloo");
  } catch (const std::exception& e) {
    rendezvous_failed(env, e.what());
  }
#else
  throw DataError("distributed: this timclr was built without Gloo (libgloo-dev was missing at configure time)");
#endif
}

Group* current_group() { return g_current.load(); }
Group* batch_norm_group() { return g_sync_bn.load() ? g_current.load() : nullptr; }

ScopedGroup::ScopedGroup(Group* group, bool sync_batch_norm)
    : previous_(g_current.exchange(group)), previous_sync_(g_sync_bn.exchange(sync_batch_norm)) {}
ScopedGroup::~ScopedGroup() {
  g_current.store(previous_);
  g_sync_bn.store(previous_sync_);
}

}  // namespace timclr::learn::dist
