#pragma once
#include <memory>
#include <string>

#include "bearnav/view/view_model.hpp"

namespace bearnav::view {

struct Endpoint {
  std::string host = "127.0.0.1";
  int port = 0;  // 0: any free port
};
// "[HOST:]PORT"; throws Error naming `option` and what was expected.
Endpoint parse_endpoint(const std::string& text, const std::string& option = "--view");

// Serves the page and its JSON/JPEG endpoints over a model on its own threads:
//   /                 the page (HTML, JS and CSS are compiled in; no network needed)
//   /api/state        JSON of a step: telemetry, vote, matches, recent history, frame counter
//   /api/image.jpg    that step's camera image
//   /api/path         taught and travelled paths
// The /api endpoints take ?step=N for a replay. The socket is bound in the constructor, so a
// port in use or a bad address is an Error before any run starts.
class ViewServer {
 public:
  ViewServer(const ViewModel& model, const Endpoint& where);
  ~ViewServer();
  ViewServer(const ViewServer&) = delete;
  ViewServer& operator=(const ViewServer&) = delete;
  int port() const;
  std::string url() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace bearnav::view
