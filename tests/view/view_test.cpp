// The web view's HTTP endpoints, over loopback on a free port.
#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <httplib.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <opencv2/imgcodecs.hpp>
#include <thread>

#include "bearnav/error.hpp"
#include "bearnav/view/view_server.hpp"
#include "test_support.hpp"

namespace bearnav::view {
namespace {

// A repeat step as the engine reports it: a 640x480 frame, three matches of which two agree.
struct FakeStep {
  TelemetryRecord record;
  cv::Mat image{480, 640, CV_8UC3, cv::Scalar(40, 90, 160)};
  Features features;
  AlignResult aligned;

  explicit FakeStep(double time) {
    record.time = time;
    record.features = 3;
    record.matches = 3;
    record.votes = 2;
    record.conclusive = true;
    record.shift_px = 12.0 + time;
    record.odometry = {time, 2.0 * time, 0.0};
    record.ground_truth = Pose2D{time, 2.0 * time + 0.1, 0.0};
    for (int i = 0; i < 3; ++i) features.keypoints.emplace_back(100.f * (i + 1), 200.f, 7.f);
    aligned.matches = {{{88, 200}, {100, 200}, 10}, {{188, 200}, {200, 200}, 12}, {{10, 10}, {300, 200}, 40}};
    aligned.vote.conclusive = true;
    aligned.vote.shift_px = 12.0;
    aligned.vote.support = 2;
    aligned.vote.inliers = {true, true, false};
    aligned.vote.scores = {0, 1, 2, 0};
    aligned.vote.curve_origin_px = 0;
    aligned.vote.curve_step_px = 6;
  }
  StepView view() const {
    StepSnapshot snapshot;
    snapshot.record = &record;
    snapshot.image = image;
    snapshot.view = &features;
    snapshot.aligned = &aligned;
    return make_step_view(snapshot);
  }
};

const nlohmann::json kTaught = {{"odometry", {{0, 0}, {1, 0}, {2, 0}}}, {"ground_truth", nlohmann::json::array()}};

nlohmann::json get_json(httplib::Client& client, const std::string& path) {
  const auto response = client.Get(path.c_str());
  EXPECT_TRUE(response) << path;
  if (!response) return nullptr;
  EXPECT_EQ(response->status, 200) << path;
  EXPECT_EQ(response->get_header_value("Content-Type"), "application/json") << path;
  return nlohmann::json::parse(response->body);
}

TEST(ViewEndpoint, ParsesHostAndPort) {
  EXPECT_EQ(parse_endpoint("8080").host, "127.0.0.1");
  EXPECT_EQ(parse_endpoint("8080").port, 8080);
  EXPECT_EQ(parse_endpoint("0.0.0.0:9000").host, "0.0.0.0");
  EXPECT_EQ(parse_endpoint("[::1]:9000").host, "::1");
  for (const char* bad : {"", "http", "99999", ":80", "localhost:", "80x"})
    EXPECT_THROW(parse_endpoint(bad), Error) << bad;
}

TEST(ViewServer, ServesEveryEndpoint) {
  ViewModel model;
  model.begin_run(kTaught, "test run");
  ViewServer server(model, {"127.0.0.1", 0});
  ASSERT_GT(server.port(), 0);
  EXPECT_EQ(server.url(), "http://127.0.0.1:" + std::to_string(server.port()) + "/");
  httplib::Client client("127.0.0.1", server.port());

  EXPECT_EQ(client.Get("/api/image.jpg")->status, 404);  // no step yet
  EXPECT_TRUE(get_json(client, "/api/state")["current"].is_null());

  model.push(FakeStep(1.0).view());
  const auto page = client.Get("/");
  ASSERT_TRUE(page);
  EXPECT_EQ(page->status, 200);
  EXPECT_NE(page->body.find("<script src=\"view.js\">"), std::string::npos);
  for (const char* asset : {"/view.js", "/view.css"}) {
    const auto response = client.Get(asset);
    ASSERT_TRUE(response) << asset;
    EXPECT_EQ(response->status, 200) << asset;
    EXPECT_GT(response->body.size(), 500u) << asset;
  }

  nlohmann::json state = get_json(client, "/api/state");
  EXPECT_EQ(state["frame"], 1);
  EXPECT_EQ(state["title"], "test run");
  EXPECT_FALSE(state["ended"].get<bool>());
  const nlohmann::json& current = state["current"];
  EXPECT_EQ(current["telemetry"]["schema"], 2);
  EXPECT_EQ(current["image"]["width"], 320);  // downscaled by half
  ASSERT_EQ(current["matches"].size(), 3u);
  EXPECT_DOUBLE_EQ(current["matches"][0][0].get<double>(), 50.0);  // view x, scaled
  EXPECT_DOUBLE_EQ(current["matches"][0][2].get<double>(), 44.0);  // map x, scaled
  EXPECT_TRUE(current["matches"][1][4].get<bool>());
  EXPECT_FALSE(current["matches"][2][4].get<bool>());
  EXPECT_EQ(current["vote"]["scores"].size(), 4u);
  EXPECT_TRUE(current["vote"]["conclusive"].get<bool>());
  EXPECT_EQ(current["features"].size(), 3u);

  const auto image = client.Get("/api/image.jpg");
  ASSERT_TRUE(image);
  EXPECT_EQ(image->get_header_value("Content-Type"), "image/jpeg");
  const cv::Mat decoded =
      cv::imdecode(std::vector<uchar>(image->body.begin(), image->body.end()), cv::IMREAD_COLOR);
  EXPECT_EQ(decoded.size(), cv::Size(320, 240));

  model.push(FakeStep(2.0).view());
  state = get_json(client, "/api/state");
  EXPECT_EQ(state["frame"], 2);
  EXPECT_EQ(state["history"]["shift_px"], nlohmann::json({13.0, 14.0}));

  const nlohmann::json path = get_json(client, "/api/path");
  EXPECT_EQ(path["taught"], kTaught);
  EXPECT_EQ(path["travelled"]["odometry"], nlohmann::json({{1.0, 2.0}, {2.0, 4.0}}));
  EXPECT_EQ(path["travelled"]["ground_truth"].size(), 2u);

  // A new run keeps the frame counter going, so pages see it as new.
  model.begin_run(kTaught, "second run");
  model.push(FakeStep(0.1).view());
  state = get_json(client, "/api/state");
  EXPECT_EQ(state["frame"], 3);
  EXPECT_EQ(state["steps"], 1);
  model.finish("finished");
  state = get_json(client, "/api/state");
  EXPECT_TRUE(state["ended"].get<bool>());
  EXPECT_EQ(state["end_message"], "finished");
  EXPECT_EQ(client.Get("/nothing-here")->status, 404);
}

TEST(ViewServer, PortInUseAndBadAddressAreErrorsAtConstruction) {
  ViewModel model;
  ViewServer first(model, {"127.0.0.1", 0});
  try {
    ViewServer second(model, {"127.0.0.1", first.port()});
    FAIL() << "a second server bound a port in use";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("cannot listen"), std::string::npos) << e.what();
  }
  // 192.0.2.1 is reserved for documentation: no machine has it.
  EXPECT_THROW(ViewServer(model, {"192.0.2.1", 0}), Error);
  EXPECT_THROW(ViewServer(model, {"no such host name.invalid", 8080}), Error);
}

// Opens a raw connection and sends `request`; reads `read_bytes` of the answer, then drops it.
void drop_connection(int port, const std::string& request, std::size_t read_bytes) {
  const int sock = ::socket(AF_INET, SOCK_STREAM, 0);
  ASSERT_GE(sock, 0);
  sockaddr_in address{};
  address.sin_family = AF_INET;
  address.sin_port = htons(static_cast<uint16_t>(port));
  address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  ASSERT_EQ(::connect(sock, reinterpret_cast<sockaddr*>(&address), sizeof(address)), 0);
  ASSERT_EQ(::send(sock, request.data(), request.size(), 0), static_cast<ssize_t>(request.size()));
  std::vector<char> buffer(read_bytes);
  std::size_t got = 0;
  while (got < read_bytes) {
    const ssize_t n = ::recv(sock, buffer.data() + got, read_bytes - got, 0);
    if (n <= 0) break;
    got += static_cast<std::size_t>(n);
  }
  EXPECT_EQ(got, read_bytes);
  ::close(sock);
}

TEST(ViewServer, SurvivesClientsThatDisconnectMidStreamAndServesSeveralAtOnce) {
  ViewModel model;
  model.begin_run(kTaught, "test run");
  for (int i = 0; i < 2000; ++i) model.push(FakeStep(i * 0.01).view());
  ViewServer server(model, {"127.0.0.1", 0});
  // The path answer is tens of kilobytes: these clients leave while it is being sent, or before
  // their request is complete.
  for (int i = 0; i < 5; ++i) {
    drop_connection(server.port(), "GET /api/path HTTP/1.1\r\nHost: x\r\n\r\n", 200);
    drop_connection(server.port(), "GET /api/image.jpg HTTP/1.1\r\nHost: x\r\n\r\n", 100);
    drop_connection(server.port(), "GET /api/sta", 0);
  }
  std::vector<std::thread> clients;
  std::atomic<int> answered{0};
  for (int c = 0; c < 6; ++c)
    clients.emplace_back([&] {
      httplib::Client client("127.0.0.1", server.port());
      for (int i = 0; i < 10; ++i) {
        const auto response = client.Get("/api/state");
        if (response && response->status == 200 &&
            nlohmann::json::parse(response->body)["frame"] == 2000)
          ++answered;
      }
    });
  for (std::thread& client : clients) client.join();
  EXPECT_EQ(answered.load(), 60);
  const auto path = httplib::Client("127.0.0.1", server.port()).Get("/api/path");
  ASSERT_TRUE(path);
  EXPECT_GT(nlohmann::json::parse(path->body)["travelled"]["odometry"].size(), 1000u);
}

TEST(ViewRecording, ReplaysWhatWasRecordedStepByStep) {
  test::TempDir dir;
  {
    Recorder recorder(dir.path(), kTaught);
    for (int i = 0; i < 3; ++i) recorder.write(FakeStep(i).view());
  }
  ViewModel model(/*keep_all_steps=*/true);
  load_recording(dir.path(), model);
  ASSERT_EQ(model.steps(), 3u);
  ViewServer server(model, {"127.0.0.1", 0});
  httplib::Client client("127.0.0.1", server.port());
  const nlohmann::json state = get_json(client, "/api/state?step=1");
  EXPECT_EQ(state["step"], 1);
  EXPECT_TRUE(state["replay"].get<bool>());
  EXPECT_TRUE(state["ended"].get<bool>());
  EXPECT_DOUBLE_EQ(state["current"]["telemetry"]["time"].get<double>(), 1.0);
  EXPECT_EQ(get_json(client, "/api/path?step=1")["travelled"]["odometry"].size(), 2u);
  EXPECT_EQ(get_json(client, "/api/path")["taught"], kTaught);
  const auto image = client.Get("/api/image.jpg?step=2");
  ASSERT_TRUE(image);
  EXPECT_EQ(image->status, 200);
  EXPECT_FALSE(cv::imdecode(std::vector<uchar>(image->body.begin(), image->body.end()),
                            cv::IMREAD_COLOR).empty());

  ViewModel broken(true);
  EXPECT_THROW(load_recording(dir.path() / "missing", broken), Error);
}

}  // namespace
}  // namespace bearnav::view
