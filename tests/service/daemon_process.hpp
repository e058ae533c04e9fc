#pragma once
// A real debrisd in a child process on an ephemeral loopback port, for the service tests.
#include <signal.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

namespace debris::test_support {

// An empty folder under the temporary directory, unique to this test process.
inline std::filesystem::path fresh_dir(const std::string& name) {
  auto dir =
      std::filesystem::temp_directory_path() / ("debris_" + name + "_" + std::to_string(getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

// Removes a test's folder while a daemon may still be deleting files in it (a finished run's
// checkpoints): an entry that vanishes under remove_all is retried, not an error.
inline void remove_dir(const std::filesystem::path& dir) {
  for (int attempt = 0; attempt < 50; ++attempt) {
    std::error_code ec;
    std::filesystem::remove_all(dir, ec);
    if (!ec) return;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  std::filesystem::remove_all(dir);  // still failing: let the error through
}

class DaemonProcess {
 public:
  // `extra`: more options for debrisd (--tokens, --tls-cert, ...); `listen` its address.
  DaemonProcess(const std::filesystem::path& data, int workers = 1, int threads = 1,
                std::vector<std::string> extra = {}, std::string listen = "127.0.0.1:0",
                long file_size_limit = 0)
      : data_(data),
        workers_(workers),
        threads_(threads),
        extra_(std::move(extra)),
        listen_(std::move(listen)),
        file_size_limit_(file_size_limit) {
    start();
  }
  ~DaemonProcess() {
    if (pid_ > 0) kill_hard();
  }

  void start() {
    const auto address_file = data_ / "test.address";
    std::filesystem::create_directories(data_);
    std::filesystem::remove(address_file);
    pid_ = fork();
    if (pid_ == 0) {
      const std::string log = (data_ / "debrisd.log").string();
      freopen(log.c_str(), "a", stderr);
      freopen(log.c_str(), "a", stdout);
      if (file_size_limit_ > 0) {
        // No file may grow beyond this (a full disk for the run's results: writes fail).
        const rlimit limit{static_cast<rlim_t>(file_size_limit_),
                           static_cast<rlim_t>(file_size_limit_)};
        setrlimit(RLIMIT_FSIZE, &limit);
      }
      std::vector<std::string> args = {DEBRISD_PATH,
                                       "--data",
                                       data_.string(),
                                       "--listen",
                                       listen_,
                                       "--workers",
                                       std::to_string(workers_),
                                       "--threads-per-run",
                                       std::to_string(threads_),
                                       "--address-file",
                                       address_file.string()};
      args.insert(args.end(), extra_.begin(), extra_.end());
      std::vector<char*> argv;
      for (auto& a : args) argv.push_back(a.data());
      argv.push_back(nullptr);
      execv(argv[0], argv.data());
      _exit(127);
    }
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(30);
    while (std::chrono::steady_clock::now() < deadline) {
      std::ifstream in(address_file);
      if (in >> address_) return;
      int status = 0;
      if (waitpid(pid_, &status, WNOHANG) == pid_) {
        pid_ = -1;
        throw std::runtime_error("debrisd exited at start; see " +
                                 (data_ / "debrisd.log").string());
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    throw std::runtime_error("debrisd did not start within 30 s");
  }

  // SIGTERM and wait; returns the exit status.
  int terminate() {
    ::kill(pid_, SIGTERM);
    int status = 0;
    waitpid(pid_, &status, 0);
    pid_ = -1;
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  }
  void kill_hard() {
    ::kill(pid_, SIGKILL);
    int status = 0;
    waitpid(pid_, &status, 0);
    pid_ = -1;
  }
  bool alive() const { return pid_ > 0 && ::kill(pid_, 0) == 0; }
  const std::string& address() const { return address_; }
  pid_t pid() const { return pid_; }
  // Resident memory of the daemon (kB), from /proc.
  long resident_kb() const {
    std::ifstream status("/proc/" + std::to_string(pid_) + "/status");
    for (std::string line; std::getline(status, line);)
      if (line.rfind("VmRSS:", 0) == 0) return std::stol(line.substr(6));
    return -1;
  }

 private:
  std::filesystem::path data_;
  int workers_, threads_;
  std::vector<std::string> extra_;
  std::string listen_;
  long file_size_limit_ = 0;
  pid_t pid_ = -1;
  std::string address_;
};

}  // namespace debris::test_support
