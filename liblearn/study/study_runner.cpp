#include "liblearn/study/study_runner.hpp"

#include <fcntl.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <condition_variable>
#include <csignal>
#include <cstdio>
#include <ctime>
#include <iomanip>
#include <iostream>
#include <map>
#include <mutex>
#include <sstream>
#include <thread>

#include "libdata/core/directory_lock.hpp"
#include "libdata/core/error.hpp"
#include "libdata/core/files.hpp"
#include "libdata/core/progress.hpp"

namespace timclr::study {

namespace {

// Seconds per unit of work (a step's max-steps; 1 for the data steps) of the reference run
// (estimate_plan): studies/results/table2-small/report.json's timings.by_kind over its plan's
// work per kind, 2 threads on a 2-core VM: pretrain 3139 s / (9 steps x 800), finetune 5096 s /
// (36 x 500), eval 379 s / 36, people 4 s. The pairs step took 127 s there with the old synth ntu;
// the realistic generator takes 118 s more for its 400 videos (README, "Synthetic data").
constexpr double kReferencePairs = 245, kReferencePeople = 4, kReferencePretrain = 3139.3 / 7200,
                 kReferenceFinetune = 5095.5 / 18000, kReferenceEval = 379.0 / 36;

using nlohmann::json;
using Clock = std::chrono::steady_clock;

std::string now_text() {
  const std::time_t t = std::time(nullptr);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", std::gmtime(&t));
  return buf;
}

int commands_done(const fs::path& folder) {
  const auto file = folder / "progress.json";
  if (!fs::exists(file)) return 0;
  return read_json(file).value("commands_done", 0);
}

// Runs `args` with the executable, output appended to `log_file`; its exit status (128 + N when
// killed by signal N). The child dies with this thread's process (PR_SET_PDEATHSIG).
int spawn(const fs::path& executable, const std::vector<std::string>& args, const fs::path& log_file) {
  std::vector<std::string> all = {executable.string()};
  all.insert(all.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (auto& a : all) argv.push_back(a.data());
  argv.push_back(nullptr);
  const std::string log_path = log_file.string();
  const pid_t parent = getpid();
  const pid_t pid = fork();
  if (pid < 0) fail("study: cannot start " + executable.string() + ": fork failed");
  if (pid == 0) {
    prctl(PR_SET_PDEATHSIG, SIGKILL);
    if (getppid() != parent) _exit(127);
    const int fd = open(log_path.c_str(), O_WRONLY | O_CREAT | O_APPEND | O_CLOEXEC, 0644);
    const int null = open("/dev/null", O_RDONLY | O_CLOEXEC);
    if (fd < 0 || null < 0) _exit(127);
    dup2(null, 0);
    dup2(fd, 1);
    dup2(fd, 2);
    execv(argv[0], argv.data());
    _exit(127);
  }
  int status = 0;
  while (waitpid(pid, &status, 0) < 0)
    if (errno != EINTR) return 127;
  if (WIFEXITED(status)) return WEXITSTATUS(status);
  if (WIFSIGNALED(status)) return 128 + WTERMSIG(status);
  return 127;
}

std::string quoted(const std::vector<std::string>& args) {
  std::string out;
  for (const auto& a : args) {
    out += out.empty() ? "" : " ";
    out += a.find_first_of(" ,=\"'") == std::string::npos || a.find('=') == 0 ? a : "'" + a + "'";
  }
  return out;
}

// The last lines of a log, for the failure message.
std::string tail_of(const fs::path& file, std::size_t lines) {
  std::error_code ec;
  if (!fs::exists(file, ec)) return {};
  std::string text = read_file(file);
  std::size_t at = text.size(), seen = 0;
  while (at > 0 && seen <= lines) {
    --at;
    if (text[at] == '\n') ++seen;
  }
  return text.substr(at == 0 ? 0 : at + 1);
}

class Scheduler {
 public:
  Scheduler(const Plan& plan, const RunOptions& options, std::ostream& log)
      : plan_(plan), options_(options), log_(log), interactive_(isatty(2) != 0) {
    threads_ = options.threads > 0
                   ? options.threads
                   : std::max(1, static_cast<int>(std::thread::hardware_concurrency()) / std::max(1, options.jobs));
    for (std::size_t i = 0; i < plan.steps.size(); ++i) {
      index_[plan.steps[i].key] = i;
      State s;
      const auto folder = plan.folder(plan.steps[i].key);
      if (fs::exists(folder / "done.json")) {
        s.status = Status::done;
        s.seconds = read_json(folder / "done.json").value("seconds", 0.0);
      }
      states_.push_back(s);
    }
  }

  PlanRunSummary run() {
    PlanRunSummary summary;
    summary.steps = plan_.steps.size();
    for (const auto& s : states_) summary.done_before += s.status == Status::done;
    const auto start = Clock::now();
    auto last_line = Clock::now() - std::chrono::hours(1);
    std::unique_lock<std::mutex> lock(mutex_);
    while (true) {
      start_ready();
      if (running_ == 0) break;
      changed_.wait_for(lock, std::chrono::seconds(1));
      const auto now = Clock::now();
      if (interactive_) {
        std::cerr << "\r" << status_line() << "\033[K" << std::flush;
      } else if (std::chrono::duration<double>(now - last_line).count() >= options_.log_every_s) {
        log_ << now_text() << " " << status_line() << "\n" << std::flush;
        last_line = now;
      }
    }
    lock.unlock();
    for (auto& t : workers_) t.join();
    if (interactive_) std::cerr << "\r\033[K" << std::flush;
    summary.seconds = std::chrono::duration<double>(Clock::now() - start).count();
    for (std::size_t i = 0; i < states_.size(); ++i) {
      const auto& s = states_[i];
      if (s.status == Status::done && s.ran) ++summary.ran;
      if (s.status == Status::failed) summary.failed.push_back(s.failure);
      if (s.status == Status::blocked)
        summary.failed.push_back(plan_.steps[i].key + " (" + plan_.steps[i].label + "): not run, an input failed");
    }
    return summary;
  }

 private:
  enum class Status { pending, running, done, failed, blocked };
  struct State {
    Status status = Status::pending;
    bool ran = false;
    double seconds = 0;
    Clock::time_point started;
    int command = 0;
    std::string failure;
  };

  // Under the lock: marks steps whose inputs failed as blocked and starts ready ones.
  void start_ready() {
    for (std::size_t i = 0; i < states_.size(); ++i) {
      auto& s = states_[i];
      if (s.status != Status::pending) continue;
      bool ready = true;
      for (const auto& in : plan_.steps[i].inputs) {
        const auto st = states_[index_.at(in.key)].status;
        if (st == Status::failed || st == Status::blocked) {
          s.status = Status::blocked;
          ready = false;
          break;
        }
        ready = ready && st == Status::done;
      }
      if (s.status == Status::blocked || !ready || running_ >= options_.jobs) continue;
      s.status = Status::running;
      s.started = Clock::now();
      ++running_;
      if (!interactive_) log_ << now_text() << " start " << plan_.steps[i].label << " (" << plan_.steps[i].key << ")\n";
      workers_.emplace_back([this, i] { execute(i); });
    }
  }

  void execute(std::size_t i) {
    const Step& step = plan_.steps[i];
    const auto folder = plan_.folder(step.key);
    const auto began = Clock::now();
    std::string failure;
    try {
      // Studies may share a store (--steps): one runner per step at a time.
      const DirectoryLock lock(folder, "study step " + step.label);
      json commands = json::array();
      for (const auto& c : step.commands) commands.push_back(c.args);
      write_json_atomic(folder / "step.json", {{"key", step.key},
                                               {"kind", step.kind},
                                               {"label", step.label},
                                               {"inputs", step.inputs},
                                               {"config", step.config},
                                               {"commands", commands}});
      for (int c = commands_done(folder); c < static_cast<int>(step.commands.size()); ++c) {
        {
          std::lock_guard<std::mutex> g(mutex_);
          states_[i].command = c;
        }
        const StepCommand& command = step.commands[c];
        std::vector<std::string> args = command.args;
        if (!command.clears.empty()) fs::remove_all(folder / command.clears);
        if (!command.resumable.empty()) {
          if (fs::exists(folder / command.resumable / "checkpoint.pt"))
            args.push_back("--resume");
          else
            fs::remove_all(folder / command.resumable);  // killed before its first checkpoint
        }
        if (command.threads) {
          args.push_back("--threads");
          args.push_back(std::to_string(threads_));
        }
        {
          std::FILE* f = std::fopen((folder / "log.txt").c_str(), "a");
          if (f) {
            std::fprintf(f, "\n== %s timclr %s\n", now_text().c_str(), quoted(args).c_str());
            std::fclose(f);
          }
        }
        const int status = spawn(options_.executable, args, folder / "log.txt");
        if (status != 0) {
          write_json_atomic(folder / "failed.json",
                            {{"command", args}, {"status", status}, {"at", now_text()}, {"log", "log.txt"}});
          const bool two_words = args.size() > 1 && args[1].rfind("-", 0) != 0;
          failure = step.key + " (" + step.label + "): `timclr " + args[0] + (two_words ? " " + args[1] : "") +
                    "` exited with status " + std::to_string(status) + ", see " + (folder / "log.txt").string() +
                    ":\n" + tail_of(folder / "log.txt", 6);
          break;
        }
        write_json_atomic(folder / "progress.json", {{"commands_done", c + 1}});
      }
      if (failure.empty()) {
        const double seconds = std::chrono::duration<double>(Clock::now() - began).count();
        std::error_code ec;
        fs::remove(folder / "failed.json", ec);
        write_json_atomic(folder / "done.json", {{"seconds", seconds}, {"work", step.work}, {"finished", now_text()}});
      }
    } catch (const std::exception& e) {
      failure = step.key + " (" + step.label + "): " + e.what();
    }
    std::lock_guard<std::mutex> g(mutex_);
    auto& s = states_[i];
    s.seconds = std::chrono::duration<double>(Clock::now() - began).count();
    s.ran = true;
    s.status = failure.empty() ? Status::done : Status::failed;
    s.failure = failure;
    --running_;
    if (interactive_) std::cerr << "\r\033[K";
    log_ << now_text() << " " << (failure.empty() ? "done " : "FAILED ") << step.label << " in "
         << clock_text(s.seconds) << (failure.empty() ? "" : ": " + failure) << "\n"
         << std::flush;
    changed_.notify_all();
  }

  // Under the lock: "12/47 steps done, running: timclr p0: pretrain [2/3] 0:01:10 | ETA 0:41:07".
  std::string status_line() const {
    std::size_t done = 0;
    std::map<std::string, std::pair<double, double>> rate;  // kind -> (seconds, work) of finished steps
    for (std::size_t i = 0; i < states_.size(); ++i)
      if (states_[i].status == Status::done && states_[i].seconds > 0) {
        ++done;
        auto& r = rate[plan_.steps[i].kind];
        r.first += states_[i].seconds;
        r.second += plan_.steps[i].work;
      } else if (states_[i].status == Status::done) {
        ++done;
      }
    double remaining = 0;
    std::string unknown;
    std::ostringstream running;
    const auto now = Clock::now();
    for (std::size_t i = 0; i < states_.size(); ++i) {
      const auto& s = states_[i];
      if (s.status != Status::pending && s.status != Status::running) continue;
      const auto& step = plan_.steps[i];
      const auto r = rate.find(step.kind);
      const double elapsed = s.status == Status::running ? std::chrono::duration<double>(now - s.started).count() : 0;
      if (s.status == Status::running)
        running << (running.tellp() > 0 ? ", " : "") << step.label << " [" << s.command + 1 << "/"
                << step.commands.size() << "] " << clock_text(elapsed);
      if (r == rate.end() || r->second.second <= 0) {
        if (unknown.empty()) unknown = step.kind;
        continue;
      }
      remaining += std::max(0.0, r->second.first / r->second.second * step.work - elapsed);
    }
    std::ostringstream o;
    o << "study: " << done << "/" << states_.size() << " steps done";
    if (running.tellp() > 0) o << ", running: " << running.str();
    o << " | ETA ";
    if (unknown.empty())
      o << clock_text(remaining / std::max(1, options_.jobs));
    else
      o << "after the first " << unknown << " step";
    return o.str();
  }

  const Plan& plan_;
  const RunOptions& options_;
  std::ostream& log_;
  bool interactive_;
  int threads_ = 1;
  std::map<std::string, std::size_t> index_;
  std::vector<State> states_;
  std::vector<std::thread> workers_;
  int running_ = 0;
  mutable std::mutex mutex_;
  std::condition_variable changed_;
};

}  // namespace

Estimate estimate_plan(const Plan& plan) {
  // Seconds per unit of work on the reference run: studies/results/table2-small (report.json's
  // timings.by_kind over the plan's work per kind), a 2-core VM, 2 threads.
  static const std::map<std::string, double> kReference = {
      {"pairs", kReferencePairs},       {"people", kReferencePeople},     {"budget", kReferencePeople},
      {"pretrain", kReferencePretrain}, {"finetune", kReferenceFinetune}, {"eval", kReferenceEval}};
  std::map<std::string, std::pair<double, double>> measured;  // kind -> seconds, work of done steps
  std::map<std::string, std::size_t> measured_steps;
  std::error_code ec;
  if (fs::is_directory(plan.store, ec))
    for (const auto& e : fs::directory_iterator(plan.store, ec)) {
      const auto done = e.path() / "done.json";
      if (!fs::exists(done, ec)) continue;
      try {
        const auto j = read_json(done);
        const std::string name = e.path().filename().string();
        const std::string kind = name.substr(0, name.find('-'));
        const double seconds = j.value("seconds", 0.0), work = j.value("work", 1.0);
        if (seconds > 0 && work > 0) {
          measured[kind].first += seconds;
          measured[kind].second += work;
          ++measured_steps[kind];
        }
      } catch (const DataError&) {  // a damaged done.json gives no speed
      }
    }
  Estimate out;
  std::map<std::string, Estimate::Kind> kinds;
  for (const auto& step : plan.steps) {
    if (step_state(plan, step) == "done") continue;
    auto& k = kinds[step.kind];
    k.kind = step.kind;
    ++k.steps;
    double rate = 0;
    if (const auto m = measured.find(step.kind); m != measured.end()) {
      rate = m->second.first / m->second.second;
      k.source = "measured: " + std::to_string(measured_steps[step.kind]) + " done steps in " + plan.store.string();
    } else if (const auto r = kReference.find(step.kind); r != kReference.end()) {
      rate = r->second;
      k.source = "reference: studies/results/table2-small, 2-core VM";
    }
    k.seconds += rate * step.work;
  }
  for (const char* kind : {"pairs", "people", "budget", "pretrain", "finetune", "eval"})
    if (kinds.count(kind)) {
      out.kinds.push_back(kinds[kind]);
      out.seconds += kinds[kind].seconds;
    }
  return out;
}

std::string step_state(const Plan& plan, const Step& step) {
  const auto folder = plan.folder(step.key);
  if (fs::exists(folder / "done.json")) return "done";
  if (fs::exists(folder / "failed.json")) return "failed";
  if (fs::exists(folder / "progress.json") || fs::exists(folder / "log.txt")) return "partial";
  return "new";
}

PlanRunSummary run_plan(const Plan& plan, const RunOptions& options, std::ostream& log) {
  if (options.jobs < 1 || options.jobs > 64) fail("--jobs " + std::to_string(options.jobs) + ": expected 1..64");
  if (options.threads < 0 || options.threads > 1024)
    fail("--threads " + std::to_string(options.threads) + ": expected 0..1024");
  if (options.dry_run) {
    PlanRunSummary summary;
    summary.steps = plan.steps.size();
    for (const auto& step : plan.steps) {
      const auto state = step_state(plan, step);
      summary.done_before += state == "done";
      log << std::left << std::setw(8) << state << " " << step.key << "  " << step.label << "\n";
      for (const auto& c : step.commands) log << "           timclr " << quoted(c.args) << "\n";
    }
    return summary;
  }
  fs::create_directories(plan.store);
  write_json_atomic(plan.root / "plan.json", plan_json(plan));
  Scheduler scheduler(plan, options, log);
  return scheduler.run();
}

}  // namespace timclr::study
