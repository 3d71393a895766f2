#include "agent.hpp"

#include <fmt/format.h>
#include <poll.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <mutex>
#include <thread>
#include <vector>

#include "dds_link.hpp"
#include "remote_controller.hpp"
#include "safeform/core/error.hpp"
#include "safeform/scenario/scenario.hpp"

extern char** environ;  // NOLINT(readability-redundant-declaration): POSIX declares it nowhere

namespace safeform::app {

int run_agent(const AgentOptions& options) {
  scenario::Scenario s = scenario::load_scenario(options.scenario_path);
  scenario::apply_overrides(s, {.controller = options.controller}, "--");
  s.simulation.validate();
  const int robots = s.simulation.team.size();
  if (options.robot < 0 || options.robot >= robots) {
    throw Error(fmt::format("--robot {}: no such robot (the scenario has robots 0..{})",
                            options.robot, robots - 1));
  }
  const control::TeamSpec team = sim::steered_team(s.simulation);
  const std::unique_ptr<control::Controller> controller =
      scenario::controller_factory(s)(options.robot, team);
  const DdsParticipant participant(options.domain, robots + 1);
  RobotLink link(participant, options.robot, RobotLink::Side::Agent);
  const std::chrono::milliseconds timeout(options.timeout_ms);
  if (!link.wait_for_peer(timeout)) {
    throw Error(fmt::format("robot {}: no world on domain {} within {} ms", options.robot,
                            options.domain, options.timeout_ms));
  }
  control::AgentOutput out;
  int steps = 0;
  while (true) {
    std::optional<ReceivedSensing> sensing = link.next_sensing(timeout);
    if (!sensing) {
      throw Error(
          fmt::format("robot {}: the world fell silent after step {} (no sensing within "
                      "{} ms)",
                      options.robot, steps - 1, options.timeout_ms));
    }
    if (sensing->step < 0) break;
    if (options.crash_at_step && sensing->step == *options.crash_at_step) {
      fmt::print("robot {}: crashing at step {} (--crash-at-step)\n", options.robot, sensing->step);
      std::fflush(stdout);
      (void)raise(SIGKILL);
    }
    const control::StepStatus status = controller->step(sensing->input, out);
    link.publish_step(sensing->step, out, status,
                      formation_tolerances(*controller, team, options.robot));
    ++steps;
  }
  fmt::print("robot {} ({}): {} steps\n", options.robot, controller->name(), steps);
  return 0;
}

namespace {

std::atomic<int> g_stop_signal{0};

extern "C" void on_stop_signal(int signal) {
  g_stop_signal = signal;
}

// One child process with its output on a pipe.
struct Child {
  std::string prefix;
  pid_t pid = -1;
  int output_fd = -1;
  bool done = false;
  int status = 0;
};

Child spawn(const std::string& prefix, std::vector<std::string> args) {
  int fds[2];
  if (pipe(fds) != 0) {
    throw Error(fmt::format("launch: cannot create a pipe: {}", std::strerror(errno)));
  }
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_adddup2(&actions, fds[1], STDOUT_FILENO);
  posix_spawn_file_actions_adddup2(&actions, fds[1], STDERR_FILENO);
  posix_spawn_file_actions_addclose(&actions, fds[0]);
  posix_spawn_file_actions_addclose(&actions, fds[1]);
  std::vector<char*> argv;
  argv.reserve(args.size() + 1);
  for (std::string& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  Child child{prefix};
  const int error = posix_spawn(&child.pid, argv[0], &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  close(fds[1]);
  if (error != 0) {
    close(fds[0]);
    throw Error(fmt::format("launch: cannot start {}: {}", args[0], std::strerror(error)));
  }
  child.output_fd = fds[0];
  return child;
}

// Copies every child's output to ours, line by line with its prefix, until every pipe closes.
void forward_output(std::vector<Child>& children) {
  std::vector<std::string> partial(children.size());
  std::vector<pollfd> fds;
  fds.reserve(children.size());
  for (const Child& c : children) fds.push_back({c.output_fd, POLLIN, 0});
  std::size_t open = children.size();
  char buffer[4096];
  while (open > 0) {
    if (poll(fds.data(), fds.size(), 100) < 0 && errno != EINTR) break;
    for (std::size_t k = 0; k < fds.size(); ++k) {
      if (fds[k].fd < 0 || (fds[k].revents & (POLLIN | POLLHUP | POLLERR)) == 0) continue;
      const ssize_t n = read(fds[k].fd, buffer, sizeof buffer);
      if (n <= 0) {
        if (!partial[k].empty()) fmt::print("[{}] {}\n", children[k].prefix, partial[k]);
        close(fds[k].fd);
        fds[k].fd = -1;
        --open;
        continue;
      }
      partial[k].append(buffer, static_cast<std::size_t>(n));
      for (std::size_t end = partial[k].find('\n'); end != std::string::npos;
           end = partial[k].find('\n')) {
        fmt::print("[{}] {}\n", children[k].prefix, partial[k].substr(0, end));
        partial[k].erase(0, end + 1);
      }
      std::fflush(stdout);
    }
  }
}

int exit_code(int status) {
  if (WIFEXITED(status)) return WEXITSTATUS(status);
  return 128 + WTERMSIG(status);
}

}  // namespace

int run_launch(const LaunchOptions& options) {
  const scenario::Scenario s = scenario::load_scenario(options.scenario_path);
  const int robots = s.simulation.team.size();
  const int domain = options.domain.value_or(1 + static_cast<int>(getpid() % 200));
  if (std::getenv("CYCLONEDDS_URI") == nullptr) {
    (void)setenv("CYCLONEDDS_URI", loopback_dds_config(robots + 1).c_str(), 0);
  }
  const std::string self = std::filesystem::read_symlink("/proc/self/exe").string();
  const std::string timeout = std::to_string(options.timeout_ms);
  std::vector<std::string> world{
      self,   "world", options.scenario_path, "--domain", std::to_string(domain), "--agent-timeout",
      timeout};
  if (!options.out_dir.empty()) world.insert(world.end(), {"--out", options.out_dir});
  if (options.controller) world.insert(world.end(), {"--controller", *options.controller});
  if (options.perception) world.insert(world.end(), {"--perception", *options.perception});
  if (options.steps) world.insert(world.end(), {"--steps", std::to_string(*options.steps)});
  if (options.seed) world.insert(world.end(), {"--seed", std::to_string(*options.seed)});
  world.insert(world.end(), {"--clock", options.clock});
  if (options.command_deadline_ms) {
    world.insert(world.end(),
                 {"--command-deadline", fmt::format("{}", *options.command_deadline_ms)});
  }

  struct sigaction action {};
  action.sa_handler = on_stop_signal;
  sigemptyset(&action.sa_mask);
  (void)sigaction(SIGINT, &action, nullptr);
  (void)sigaction(SIGTERM, &action, nullptr);

  std::vector<Child> children;
  children.push_back(spawn("world", world));
  for (int i = 0; i < robots; ++i) {
    std::vector<std::string> agent{self,
                                   "agent",
                                   options.scenario_path,
                                   "--robot",
                                   std::to_string(i),
                                   "--domain",
                                   std::to_string(domain),
                                   "--timeout",
                                   timeout};
    if (options.controller) agent.insert(agent.end(), {"--controller", *options.controller});
    children.push_back(spawn(fmt::format("robot {}", i), agent));
  }
  fmt::print("launch: world and {} agents on DDS domain {}\n", robots, domain);
  std::fflush(stdout);
  std::thread forwarding([&] { forward_output(children); });

  // Supervise: the world's end ends the run; a failed agent or a stop signal ends everyone.
  int result = -1;
  bool stopping = false;
  const auto stop_all = [&](int signal) {
    for (Child& c : children) {
      if (!c.done) (void)kill(c.pid, signal);
    }
  };
  auto world_done_at = std::chrono::steady_clock::time_point::max();
  while (true) {
    bool all_done = true;
    for (std::size_t k = 0; k < children.size(); ++k) {
      Child& c = children[k];
      if (c.done) continue;
      if (waitpid(c.pid, &c.status, WNOHANG) == c.pid) {
        c.done = true;
        if (k == 0) {
          if (result < 0) result = exit_code(c.status);
          world_done_at = std::chrono::steady_clock::now();
        } else if (exit_code(c.status) != 0 && !stopping) {
          fmt::print(stderr, "launch: robot {}'s agent failed (exit {}): stopping the run\n", k - 1,
                     exit_code(c.status));
          result = exit_code(c.status);
          stopping = true;
          stop_all(SIGTERM);
        }
      }
      all_done = all_done && c.done;
    }
    if (all_done) break;
    if (g_stop_signal != 0 && !stopping) {
      stopping = true;
      result = 130;
      stop_all(SIGTERM);
    }
    // Agents get a few seconds after the world's end to read that the run is over.
    if (std::chrono::steady_clock::now() - world_done_at > std::chrono::seconds(5) && !stopping) {
      stopping = true;
      stop_all(SIGTERM);
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  forwarding.join();
  return result;
}

}  // namespace safeform::app
