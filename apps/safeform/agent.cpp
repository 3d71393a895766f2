#include "agent.hpp"

#include <fcntl.h>
#include <fmt/format.h>
#include <poll.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <charconv>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <mutex>
#include <thread>
#include <utility>
#include <vector>

#include "dds_link.hpp"
#include "remote_controller.hpp"
#include "safeform/core/error.hpp"
#include "safeform/scenario/scenario.hpp"

extern char** environ;  // NOLINT(readability-redundant-declaration): POSIX declares it nowhere

namespace safeform::app {
namespace {

// How long an agent waits for its teammates' agents before it says hello.
constexpr std::chrono::milliseconds kTeamWait{5000};

}  // namespace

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
  TeamMessages team_messages(participant, s.simulation.network.delay_steps + 1, s.simulation.dt_s);
  RobotLink link(participant, options.robot, RobotLink::Side::Agent);
  const std::chrono::milliseconds timeout(options.timeout_ms);
  // Its teammates first, so that the first messages reach everyone (a restarted agent whose
  // teammates are not all there goes on after the limit: what does not come is missing).
  if (!team_messages.wait_for_team(robots, std::min(timeout, kTeamWait))) {
    fmt::print("robot {}: not every teammate's agent found within {} ms; going on\n", options.robot,
               std::min(timeout, kTeamWait).count());
  }
  if (!link.wait_for_peer(timeout)) {
    throw Error(fmt::format("robot {}: no world on domain {} within {} ms", options.robot,
                            options.domain, options.timeout_ms));
  }
  control::AgentOutput out;
  int steps = 0;
  int answered = -1;  // the last step answered
  while (true) {
    std::optional<ReceivedSensing> sensing = link.next_sensing(timeout);
    if (!sensing) {
      throw Error(
          fmt::format("robot {}: the world fell silent after step {} (no sensing within "
                      "{} ms)",
                      options.robot, answered, options.timeout_ms));
    }
    if (sensing->step < 0) break;
    // Sent again for another agent of this robot that said hello: the controller moves on once.
    if (sensing->step <= answered) continue;
    if (options.crash_at_step && sensing->step == *options.crash_at_step) {
      fmt::print("robot {}: crashing at step {} (--crash-at-step)\n", options.robot, sensing->step);
      std::fflush(stdout);
      (void)raise(SIGKILL);
    }
    team_messages.publish(own_message(options.robot, sensing->input, out));
    AgentWireReport report = team_messages.gather(*sensing);
    report.sensing_bytes = sensing->wire_bytes;
    const control::StepStatus status = controller->step(sensing->input, out);
    link.publish_step(sensing->step, out, status,
                      formation_tolerances(*controller, team, options.robot), report);
    answered = sensing->step;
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
  int robot = -1;  // −1: the world
  std::vector<std::string> args;
  pid_t pid = -1;
  int output_fd = -1;  // −1 once the forwarder has read it to its end
  bool done = false;
  int status = 0;
};

Child spawn(const std::string& prefix, int robot, std::vector<std::string> args) {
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
  Child child{prefix, robot, {}};
  const int error = posix_spawn(&child.pid, argv[0], &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  close(fds[1]);
  if (error != 0) {
    close(fds[0]);
    throw Error(fmt::format("launch: cannot start {}: {}", args[0], std::strerror(error)));
  }
  (void)fcntl(fds[0], F_SETFD, FD_CLOEXEC);  // a later child does not inherit it
  child.output_fd = fds[0];
  child.args = std::move(args);
  return child;
}

// The processes of a launch, shared by the supervisor (which may start agents again) and the
// forwarder of their output.
struct Children {
  std::mutex guard;
  std::vector<Child> list;  // the world first; a restarted agent is a new entry
  bool adding = true;       // false once no process will be started any more
};

// Copies every child's output to ours, line by line with its prefix, until every pipe has closed
// and no child will be added.
void forward_output(Children& children) {
  std::vector<std::string> partial;
  std::vector<pollfd> fds;
  std::vector<std::size_t> which;
  char buffer[4096];
  while (true) {
    fds.clear();
    which.clear();
    {
      const std::lock_guard lock(children.guard);
      partial.resize(children.list.size());
      for (std::size_t k = 0; k < children.list.size(); ++k) {
        if (children.list[k].output_fd < 0) continue;
        fds.push_back({children.list[k].output_fd, POLLIN, 0});
        which.push_back(k);
      }
      if (fds.empty() && !children.adding) return;
    }
    if (fds.empty()) {
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
      continue;
    }
    if (poll(fds.data(), fds.size(), 100) < 0 && errno != EINTR) return;
    for (std::size_t f = 0; f < fds.size(); ++f) {
      if ((fds[f].revents & (POLLIN | POLLHUP | POLLERR)) == 0) continue;
      const std::size_t k = which[f];
      const ssize_t n = read(fds[f].fd, buffer, sizeof buffer);
      const std::lock_guard lock(children.guard);
      const std::string& prefix = children.list[k].prefix;
      if (n <= 0) {
        if (!partial[k].empty()) fmt::print("[{}] {}\n", prefix, partial[k]);
        close(fds[f].fd);
        children.list[k].output_fd = -1;
        continue;
      }
      partial[k].append(buffer, static_cast<std::size_t>(n));
      for (std::size_t end = partial[k].find('\n'); end != std::string::npos;
           end = partial[k].find('\n')) {
        fmt::print("[{}] {}\n", prefix, partial[k].substr(0, end));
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

std::string ending(int status) {
  if (WIFSIGNALED(status)) return fmt::format("signal {}", WTERMSIG(status));
  return fmt::format("exit {}", WEXITSTATUS(status));
}

// --crash-agent ROBOT:STEP.
std::pair<int, int> parse_crash_agent(const std::string& text, int robots) {
  int robot = -1;
  int step = -1;
  const char* end = text.data() + text.size();
  const auto [robot_end, robot_error] = std::from_chars(text.data(), end, robot);
  const bool parsed = robot_error == std::errc() && robot_end != end && *robot_end == ':' &&
                      std::from_chars(robot_end + 1, end, step).ptr == end;
  if (!parsed || step < 0) {
    throw Error(fmt::format("--crash-agent must be ROBOT:STEP, e.g. 3:100 (got '{}')", text));
  }
  if (robot < 0 || robot >= robots) {
    throw Error(fmt::format("--crash-agent {}: no such robot (the scenario has robots 0..{})", text,
                            robots - 1));
  }
  return {robot, step};
}

}  // namespace

int run_launch(const LaunchOptions& options) {
  const scenario::Scenario s = scenario::load_scenario(options.scenario_path);
  const int robots = s.simulation.team.size();
  std::optional<std::pair<int, int>> crash;
  if (options.crash_agent) crash = parse_crash_agent(*options.crash_agent, robots);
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
  const auto agent_args = [&](int robot) {
    std::vector<std::string> agent{self,
                                   "agent",
                                   options.scenario_path,
                                   "--robot",
                                   std::to_string(robot),
                                   "--domain",
                                   std::to_string(domain),
                                   "--timeout",
                                   timeout};
    if (options.controller) agent.insert(agent.end(), {"--controller", *options.controller});
    return agent;
  };

  struct sigaction action {};
  action.sa_handler = on_stop_signal;
  sigemptyset(&action.sa_mask);
  (void)sigaction(SIGINT, &action, nullptr);
  (void)sigaction(SIGTERM, &action, nullptr);

  Children children;
  children.list.push_back(spawn("world", -1, world));
  for (int i = 0; i < robots; ++i) {
    std::vector<std::string> agent = agent_args(i);
    if (crash && crash->first == i) {
      agent.insert(agent.end(), {"--crash-at-step", std::to_string(crash->second)});
    }
    children.list.push_back(spawn(fmt::format("robot {}", i), i, agent));
  }
  fmt::print("launch: world and {} agents on DDS domain {}\n", robots, domain);
  std::fflush(stdout);
  std::thread forwarding([&] { forward_output(children); });

  // Supervise: the world's end ends the run; a failed agent is started again (--respawn) or ends
  // everyone, as a stop signal does.
  int result = -1;
  bool stopping = false;
  std::vector<int> restarts(static_cast<std::size_t>(robots), 0);
  const auto stop_all = [&](int signal) {
    for (Child& c : children.list) {
      if (!c.done) (void)kill(c.pid, signal);
    }
  };
  auto world_done_at = std::chrono::steady_clock::time_point::max();
  while (true) {
    bool all_done = true;
    {
      const std::lock_guard lock(children.guard);
      for (std::size_t k = 0; k < children.list.size(); ++k) {
        Child& c = children.list[k];
        if (c.done) continue;
        if (waitpid(c.pid, &c.status, WNOHANG) == c.pid) {
          c.done = true;
          if (c.robot < 0) {
            if (result < 0) result = exit_code(c.status);
            world_done_at = std::chrono::steady_clock::now();
            children.adding = false;
          } else if (exit_code(c.status) != 0 && !stopping) {
            int& count = restarts[static_cast<std::size_t>(c.robot)];
            if (options.respawn && children.adding && count < kMaxRespawns) {
              ++count;
              fmt::print(stderr,
                         "launch: robot {}'s agent ended ({}): starting it again ({} of {})\n",
                         c.robot, ending(c.status), count, kMaxRespawns);
              children.list.push_back(spawn(children.list[k].prefix, c.robot, agent_args(c.robot)));
              all_done = false;
              continue;
            }
            fmt::print(stderr, "launch: robot {}'s agent failed ({}): stopping the run\n", c.robot,
                       ending(c.status));
            result = exit_code(c.status);
            stopping = true;
            stop_all(SIGTERM);
          }
        }
        all_done = all_done && c.done;
      }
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
      if (stopping) children.adding = false;
    }
    if (all_done) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  forwarding.join();
  return result;
}

}  // namespace safeform::app
