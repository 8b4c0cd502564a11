// Helpers of the ROS tests: a free loopback port for roscore, and child processes (roscore,
// the fake PR2, `pbd serve --robot ros`) ended with their process group.
#pragma once

#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <memory>
#include <string>
#include <thread>
#include <vector>

namespace pbd::rostest {

// A TCP port nobody listens on now (the kernel's pick for port 0).
inline int freePort() {
  int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  addr.sin_port = 0;
  ::bind(fd, reinterpret_cast<sockaddr*>(&addr), sizeof(addr));
  socklen_t len = sizeof(addr);
  ::getsockname(fd, reinterpret_cast<sockaddr*>(&addr), &len);
  ::close(fd);
  return ntohs(addr.sin_port);
}

// A child process in its own process group, ended (SIGINT, then SIGKILL) when destroyed.
// With `stdout_path`, its standard output (and error) goes to that file.
class Child {
 public:
  explicit Child(const std::vector<std::string>& argv, const std::string& stdout_path = "") {
    pid_ = ::fork();
    if (pid_ == 0) {
      ::setpgid(0, 0);
      if (!stdout_path.empty()) {
        const int fd = ::open(stdout_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
        if (fd >= 0) {
          ::dup2(fd, 1);
          ::dup2(fd, 2);
          ::close(fd);
        }
      }
      std::vector<char*> args;
      for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
      args.push_back(nullptr);
      ::execvp(args[0], args.data());
      ::_exit(127);
    }
    ::setpgid(pid_, pid_);
  }
  ~Child() {
    if (pid_ <= 0) return;
    ::kill(-pid_, SIGINT);
    for (int i = 0; i < 100; ++i) {  // up to 5 s for roslaunch to end its master and rosout
      if (::waitpid(pid_, nullptr, WNOHANG) == pid_) {
        ::kill(-pid_, SIGKILL);  // anything of the group still left
        return;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    ::kill(-pid_, SIGKILL);
    ::waitpid(pid_, nullptr, 0);
  }
  // Sends `sig` to the whole process group: SIGKILL
  // is a backend that dies with no chance to clean up.
  void signal(int sig) const {
    if (pid_ > 0) ::kill(-pid_, sig);
  }
  // True while the process runs.
  bool running() const { return pid_ > 0 && ::waitpid(pid_, nullptr, WNOHANG) == 0; }
  Child(const Child&) = delete;
  Child& operator=(const Child&) = delete;

 private:
  pid_t pid_ = -1;
};

// Starts roscore on a free loopback port (in *core) and points this process and the children
// it starts at it, with ROS's home and logs in `dir`. Returns the master URI. With
// `master_only`, rosmaster alone in *core's process group (roscore's roslaunch puts rosmaster
// and rosout in groups of their own, so a signal to roscore's group does not reach them).
inline std::string startRoscore(const std::string& dir, std::unique_ptr<Child>* core, bool master_only = false) {
  const int port = freePort();
  const std::string master = "http://127.0.0.1:" + std::to_string(port);
  ::setenv("ROS_MASTER_URI", master.c_str(), 1);
  ::setenv("ROS_IP", "127.0.0.1", 1);
  ::unsetenv("ROS_HOSTNAME");
  ::setenv("ROS_HOME", dir.c_str(), 1);
  ::setenv("ROS_LOG_DIR", dir.c_str(), 1);
  *core = master_only ? std::make_unique<Child>(std::vector<std::string>{"rosmaster", "--core", "-p",
                                                                         std::to_string(port)})
                      : std::make_unique<Child>(std::vector<std::string>{"roscore", "-p", std::to_string(port)});
  return master;
}

}  // namespace pbd::rostest
