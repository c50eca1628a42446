#include "view_session.hpp"

#include <chrono>
#include <cmath>
#include <iostream>
#include <thread>

namespace bearnav::cli {
namespace {

double wall_seconds() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

}  // namespace

void ViewSession::add_options(Args& args) {
  args.option("view", "[HOST:]PORT",
              "serve a live web view of the run (host 127.0.0.1 unless given; port 0: any free "
              "port); a simulated robot then runs in real time")
      .option("view-linger", "S",
              "after the run, keep serving the view S seconds (default: until Ctrl-C)");
}

ViewSession::ViewSession(const Args& args, const std::atomic<bool>* stop) : stop_(stop) {
  if (args.has("view-linger")) {
    linger_ = args.get_number("view-linger");
    if (!(*linger_ >= 0)) throw Error("--view-linger: expected seconds >= 0, got " + args.get("view-linger"));
  }
  if (!args.has("view")) return;
  server_ = std::make_unique<view::ViewServer>(model_, view::parse_endpoint(args.get("view")));
  std::cerr << "view: " << server_->url() << " (open it in a browser)" << std::endl;
}

ViewSession::~ViewSession() = default;

void ViewSession::begin_run(const std::string& title, const Map* map) {
  nlohmann::json taught = map ? view::taught_path_json(*map) : nlohmann::json::object();
  if (record_dir_) recorder_ = std::make_unique<view::Recorder>(*record_dir_, taught);
  model_.begin_run(std::move(taught), title);
  pace_started_ = false;
}

void ViewSession::on_step(const StepSnapshot& snapshot) {
  if ((!active() && !recorder_) || !snapshot.record) return;
  std::optional<view::StepView> step;
  try {
    step = view::make_step_view(snapshot);
  } catch (const std::exception& e) {
    if (!view_error_logged_) std::cerr << "view: " << e.what() << " (the run goes on)" << std::endl;
    view_error_logged_ = true;
  }
  if (step && recorder_) {
    try {
      recorder_->write(*step);
    } catch (const std::exception& e) {
      std::cerr << "record: " << e.what() << "; recording stopped, the run goes on" << std::endl;
      recorder_.reset();
    }
  }
  if (!active()) return;
  if (step) {
    try {
      model_.push(std::move(*step));
    } catch (const std::exception& e) {
      if (!view_error_logged_) std::cerr << "view: " << e.what() << " (the run goes on)" << std::endl;
      view_error_logged_ = true;
    }
  }
  // Pacing: robot time never runs ahead of the wall clock. Only a simulated robot gets ahead; a
  // live one is already held to the wall clock by the engine, so this never sleeps for it.
  const double now = wall_seconds();
  if (!pace_started_) {
    wall_start_ = now - snapshot.record->time;
    pace_started_ = true;
  }
  const double ahead = wall_start_ + snapshot.record->time - now;
  if (ahead > 0) std::this_thread::sleep_for(std::chrono::duration<double>(ahead));
}

void ViewSession::finish(const std::string& message) {
  if (!active()) return;
  model_.finish(message);
  if (linger_)
    std::cerr << "view: run " << message << "; serving " << server_->url() << " for " << *linger_
              << " s more" << std::endl;
  else
    std::cerr << "view: run " << message << "; serving " << server_->url()
              << " until Ctrl-C" << std::endl;
  const double until = wall_seconds() + (linger_ ? *linger_ : INFINITY);
  while (wall_seconds() < until && !(stop_ && stop_->load()))
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
}

}  // namespace bearnav::cli
