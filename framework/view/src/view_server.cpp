#include "bearnav/view/view_server.hpp"

#include <httplib.h>

#include <atomic>
#include <chrono>
#include <iostream>
#include <thread>

#include "bearnav/error.hpp"

namespace bearnav::view {

// The page, compiled in from web/ by CMake.
extern const char* const kIndexHtml;
extern const char* const kViewJs;
extern const char* const kViewCss;

namespace {

std::optional<std::size_t> step_parameter(const httplib::Request& request) {
  if (!request.has_param("step")) return std::nullopt;
  try {
    return static_cast<std::size_t>(std::stoul(request.get_param_value("step")));
  } catch (const std::exception&) {
    return std::nullopt;
  }
}

void no_cache(httplib::Response& response) { response.set_header("Cache-Control", "no-store"); }

}  // namespace

Endpoint parse_endpoint(const std::string& text, const std::string& option) {
  Endpoint endpoint;
  std::string port = text;
  const std::size_t colon = text.rfind(':');
  if (colon != std::string::npos) {
    endpoint.host = text.substr(0, colon);
    port = text.substr(colon + 1);
    if (endpoint.host.size() >= 2 && endpoint.host.front() == '[' && endpoint.host.back() == ']')
      endpoint.host = endpoint.host.substr(1, endpoint.host.size() - 2);
  }
  const auto bad = [&] {
    return Error(option + ": expected [HOST:]PORT with PORT 0-65535, got '" + text + "'");
  };
  if (endpoint.host.empty() || port.empty() || port.size() > 5 ||
      port.find_first_not_of("0123456789") != std::string::npos)
    throw bad();
  endpoint.port = std::stoi(port);
  if (endpoint.port > 65535) throw bad();
  return endpoint;
}

struct ViewServer::Impl {
  httplib::Server server;
  std::thread thread;
  Endpoint where;
  std::atomic<bool> listen_returned{false};
};

ViewServer::ViewServer(const ViewModel& model, const Endpoint& where) : impl_(std::make_unique<Impl>()) {
  httplib::Server& server = impl_->server;
  impl_->where = where;
  // SO_REUSEADDR only: httplib's default also sets SO_REUSEPORT, which would let a second view
  // share a port already in use instead of failing.
  server.set_socket_options([](socket_t sock) {
    int yes = 1;
    setsockopt(sock, SOL_SOCKET, SO_REUSEADDR, &yes, sizeof(yes));
  });
  // Short keep-alive so that tabs left open do not hold all the worker threads.
  server.set_keep_alive_timeout(2);
  server.set_read_timeout(5);
  server.set_write_timeout(5);
  server.Get("/", [](const httplib::Request&, httplib::Response& response) {
    response.set_content(kIndexHtml, "text/html; charset=utf-8");
  });
  server.Get("/view.js", [](const httplib::Request&, httplib::Response& response) {
    response.set_content(kViewJs, "text/javascript; charset=utf-8");
  });
  server.Get("/view.css", [](const httplib::Request&, httplib::Response& response) {
    response.set_content(kViewCss, "text/css; charset=utf-8");
  });
  server.Get("/api/state", [&model](const httplib::Request& request, httplib::Response& response) {
    no_cache(response);
    response.set_content(model.state(step_parameter(request)).dump(), "application/json");
  });
  server.Get("/api/path", [&model](const httplib::Request& request, httplib::Response& response) {
    no_cache(response);
    response.set_content(model.path(step_parameter(request)).dump(), "application/json");
  });
  server.Get("/api/image.jpg", [&model](const httplib::Request& request, httplib::Response& response) {
    no_cache(response);
    const std::string jpeg = model.image_jpeg(step_parameter(request));
    if (jpeg.empty()) {
      response.status = 404;
      response.set_content("no camera image yet", "text/plain");
      return;
    }
    response.set_content(jpeg, "image/jpeg");
  });
  // A handler error answers that request with 500 and is logged; it never reaches the robot.
  server.set_exception_handler([](const httplib::Request& request, httplib::Response& response,
                                  std::exception_ptr error) {
    std::string what = "unknown error";
    try {
      std::rethrow_exception(error);
    } catch (const std::exception& e) {
      what = e.what();
    } catch (...) {
    }
    std::cerr << "view: " << request.path << ": " << what << std::endl;
    response.status = 500;
    response.set_content(what, "text/plain");
  });

  const std::string address = where.host + ":" + std::to_string(where.port);
  if (where.port == 0) {
    impl_->where.port = server.bind_to_any_port(where.host);
    if (impl_->where.port < 0)
      throw Error("--view " + address + ": cannot listen there (not an address of this machine?)");
  } else if (!server.bind_to_port(where.host, where.port)) {
    throw Error("--view " + address +
                ": cannot listen there (port in use, or not an address of this machine)");
  }
  impl_->thread = std::thread([this] {
    impl_->server.listen_after_bind();
    impl_->listen_returned = true;
  });
  // stop() is a no-op before the accept loop runs, so the destructor could otherwise hang on a
  // server it stopped too early; returning only once it serves also makes url() true at once.
  while (!server.is_running() && !impl_->listen_returned) std::this_thread::sleep_for(std::chrono::milliseconds(1));
}

ViewServer::~ViewServer() {
  impl_->server.stop();
  if (impl_->thread.joinable()) impl_->thread.join();
}

int ViewServer::port() const { return impl_->where.port; }

std::string ViewServer::url() const {
  const std::string& host = impl_->where.host;
  const bool any = host == "0.0.0.0" || host == "::";
  const std::string shown = any ? "127.0.0.1" : host.find(':') != std::string::npos ? "[" + host + "]" : host;
  return "http://" + shown + ":" + std::to_string(impl_->where.port) + "/";
}

}  // namespace bearnav::view
