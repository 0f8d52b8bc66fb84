#include "tools/learn_executable.hpp"

#include <pthread.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <csignal>
#include <cstring>
#include <thread>

#include "libdata/core/error.hpp"

namespace timclr::cli {

std::filesystem::path learn_executable(const char* argv0) {
  std::error_code ec;
  const auto self = std::filesystem::read_symlink("/proc/self/exe", ec);
  return (ec ? std::filesystem::path(argv0 ? argv0 : "").parent_path() : self.parent_path()) / "timclr-learn";
}

LearnOutput run_learn_executable(const std::vector<std::string>& args, const std::string& input) {
  const auto program = learn_executable(nullptr);
  int to_child[2], from_child[2];
  if (pipe(to_child) != 0) fail("cannot start " + program.string() + ": pipe: " + std::strerror(errno));
  if (pipe(from_child) != 0) {
    close(to_child[0]);
    close(to_child[1]);
    fail("cannot start " + program.string() + ": pipe: " + std::strerror(errno));
  }
  std::vector<std::string> all = {program.string()};
  all.insert(all.end(), args.begin(), args.end());
  std::vector<char*> argv;
  argv.reserve(all.size() + 1);
  for (auto& a : all) argv.push_back(a.data());
  argv.push_back(nullptr);
  const pid_t pid = fork();
  if (pid == 0) {
    dup2(to_child[0], STDIN_FILENO);
    dup2(from_child[1], STDOUT_FILENO);
    for (int fd : {to_child[0], to_child[1], from_child[0], from_child[1]}) close(fd);
    execv(argv[0], argv.data());
    _exit(127);
  }
  close(to_child[0]);
  close(from_child[1]);
  if (pid < 0) {
    close(to_child[1]);
    close(from_child[0]);
    fail("cannot start " + program.string() + ": fork failed");
  }
  // The input is written beside the read of the output, so that neither pipe fills and blocks.
  std::thread writer([fd = to_child[1], &input] {
    // A child that exits before reading it all must not kill this process: SIGPIPE, which a
    // write raises in the thread that wrote, is blocked here (the write then fails with EPIPE).
    sigset_t pipe_signal;
    sigemptyset(&pipe_signal);
    sigaddset(&pipe_signal, SIGPIPE);
    pthread_sigmask(SIG_BLOCK, &pipe_signal, nullptr);
    std::size_t done = 0;
    while (done < input.size()) {
      const ssize_t n = write(fd, input.data() + done, input.size() - done);
      if (n <= 0 && errno != EINTR) break;
      if (n > 0) done += static_cast<std::size_t>(n);
    }
    close(fd);
  });
  LearnOutput out;
  char buffer[65536];
  for (;;) {
    const ssize_t n = read(from_child[0], buffer, sizeof buffer);
    if (n > 0) out.output.append(buffer, static_cast<std::size_t>(n));
    if (n == 0 || (n < 0 && errno != EINTR)) break;
  }
  close(from_child[0]);
  writer.join();
  int status = 0;
  while (waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  out.status = WIFEXITED(status) ? WEXITSTATUS(status) : WIFSIGNALED(status) ? 128 + WTERMSIG(status) : -1;
  return out;
}

}  // namespace timclr::cli
