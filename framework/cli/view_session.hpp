#pragma once
#include <atomic>
#include <memory>
#include <optional>
#include <string>

#include "bearnav/cli_args.hpp"
#include "bearnav/engine.hpp"
#include "bearnav/view/view_server.hpp"

namespace bearnav::cli {

// --view and --view-linger of teach, repeat and demo: the web view of the run, and pacing of a
// simulated robot to the wall clock so that there is something to watch.
class ViewSession {
 public:
  static void add_options(Args& args);
  // Binds the server when --view was given, so a bad address fails before the run starts.
  ViewSession(const Args& args, const std::atomic<bool>* stop);
  ~ViewSession();
  bool active() const { return server_ != nullptr; }

  // Saves every step of the runs that follow in `dir` for 'bearnav view DIR' (repeat --record).
  void record_to(const std::filesystem::path& dir) { record_dir_ = dir; }

  void begin_run(const std::string& title, const Map* map);
  // For RunHooks::on_step. Never throws: a view error is logged once and the run goes on.
  void on_step(const StepSnapshot& snapshot);
  // The run ended; keeps serving for --view-linger seconds, or until Ctrl-C.
  void finish(const std::string& message);
  // The run failed: the page says so, without lingering, so the error reaches the user at once.
  void fail(const std::string& message) { model_.finish(message); }

 private:
  view::ViewModel model_;
  std::unique_ptr<view::ViewServer> server_;
  const std::atomic<bool>* stop_;
  std::optional<double> linger_;
  std::optional<std::filesystem::path> record_dir_;
  std::unique_ptr<view::Recorder> recorder_;
  double wall_start_ = 0.0;  // steady clock seconds at the run's robot time 0
  bool pace_started_ = false;
  bool view_error_logged_ = false;
};

}  // namespace bearnav::cli
