#include "dataset.hpp"

#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "bearnav/error.hpp"
#include "bearnav/file_io.hpp"
#include "bearnav/image_io.hpp"

namespace fs = std::filesystem;

namespace bearnav::bench {
namespace {

std::vector<std::string> split_csv_line(const std::string& line) {
  std::vector<std::string> fields;
  std::string field;
  std::istringstream in(line);
  while (std::getline(in, field, ',')) fields.push_back(field);
  if (!line.empty() && line.back() == ',') fields.emplace_back();
  for (auto& f : fields)
    if (!f.empty() && f.back() == '\r') f.pop_back();
  return fields;
}

void read_dataset_json(const fs::path& folder, Dataset& dataset) {
  const fs::path file = folder / "dataset.json";
  const nlohmann::json json = read_json_file(file, "dataset.json", /*allow_comments=*/true);
  if (!json.is_object()) throw Error(file.string() + ": expected a JSON object");
  if (!json.contains("tolerance_px") || !json["tolerance_px"].is_number() ||
      !(json["tolerance_px"].get<double>() > 0))
    throw Error(file.string() + ": /tolerance_px: expected a positive number of pixels (35 by "
                                "the community's convention)");
  dataset.tolerance_px = json["tolerance_px"].get<double>();
  if (json.contains("name") && !json["name"].is_string())
    throw Error(file.string() + ": /name: expected a string, got " + json["name"].dump());
  dataset.name = json.value("name", folder.filename().string());
  if (json.contains("image_size")) {
    const nlohmann::json& size = json["image_size"];
    if (!size.is_array() || size.size() != 2 || !size[0].is_number_integer() ||
        !size[1].is_number_integer() || size[0].get<int>() < 1 || size[1].get<int>() < 1)
      throw Error(file.string() + ": /image_size: expected [width, height] in pixels, got " +
                  size.dump());
    dataset.image_size = cv::Size(size[0].get<int>(), size[1].get<int>());
  }
}

}  // namespace

Dataset load_dataset(const fs::path& folder, bool read_all_images) {
  if (!fs::is_directory(folder))
    throw Error(folder.string() + ": not a folder; --dataset expects a folder with dataset.json "
                                  "and pairs.csv");
  Dataset dataset;
  dataset.folder = folder;
  read_dataset_json(folder, dataset);

  const fs::path csv = folder / "pairs.csv";
  std::ifstream in(csv);
  if (!in) throw Error(csv.string() + ": cannot read the file; a dataset folder needs pairs.csv");
  std::string line;
  std::getline(in, line);
  const std::vector<std::string> header = split_csv_line(line);
  auto column = [&](const std::string& name, bool required) {
    for (size_t i = 0; i < header.size(); ++i)
      if (header[i] == name) return static_cast<int>(i);
    if (required)
      throw Error(csv.string() + ": line 1: missing column '" + name +
                  "'; expected at least map,view,shift_px");
    return -1;
  };
  const int map_col = column("map", true), view_col = column("view", true);
  const int shift_col = column("shift_px", true);
  const int place_col = column("place", false), map_session_col = column("map_session", false);
  const int view_session_col = column("view_session", false);

  std::map<std::string, int> image_index;
  auto image_for = [&](const std::string& relative, int line_number, const char* column_name) {
    auto [it, inserted] =
        image_index.emplace(relative, static_cast<int>(dataset.image_paths.size()));
    if (inserted) {
      dataset.image_paths.push_back(relative);
      dataset.image_origins.push_back(csv.string() + ": line " + std::to_string(line_number) +
                                      ": column " + column_name);
    }
    return it->second;
  };

  for (int line_number = 2; std::getline(in, line); ++line_number) {
    if (line.empty() || line == "\r") continue;
    const std::vector<std::string> fields = split_csv_line(line);
    const auto field = [&](int col) { return col >= 0 && col < static_cast<int>(fields.size())
                                                 ? fields[col] : std::string("-"); };
    if (static_cast<int>(fields.size()) != static_cast<int>(header.size()))
      throw Error(csv.string() + ": line " + std::to_string(line_number) + ": has " +
                  std::to_string(fields.size()) + " fields; expected " +
                  std::to_string(header.size()) + " as in the header");
    ImagePair pair;
    try {
      size_t used = 0;
      pair.shift_px = std::stoi(fields[shift_col], &used);
      if (used != fields[shift_col].size()) throw std::invalid_argument("trailing text");
    } catch (const std::exception&) {
      throw Error(csv.string() + ": line " + std::to_string(line_number) +
                  ": column shift_px: expected an integer number of pixels, got '" +
                  fields[shift_col] + "'");
    }
    pair.map_image = image_for(fields[map_col], line_number, "map");
    pair.view_image = image_for(fields[view_col], line_number, "view");
    pair.line = line_number;
    pair.place = field(place_col);
    pair.map_session = field(map_session_col);
    pair.view_session = field(view_session_col);
    dataset.pairs.push_back(std::move(pair));
  }
  if (dataset.pairs.empty()) throw Error(csv.string() + ": no pairs; expected at least one row");
  dataset.images.resize(dataset.image_paths.size());
  if (read_all_images) read_images(dataset, std::vector<bool>(dataset.image_paths.size(), true));
  return dataset;
}

void read_images(Dataset& dataset, const std::vector<bool>& wanted) {
  for (size_t i = 0; i < dataset.image_paths.size(); ++i) {
    if (!wanted[i] || !dataset.images[i].empty()) continue;
    try {
      dataset.images[i] = read_gray_image(dataset.folder / dataset.image_paths[i]);
    } catch (const Error& e) {
      throw Error(dataset.image_origins[i] + ": " + e.what());
    }
  }
  for (const ImagePair& pair : dataset.pairs) {
    const cv::Mat& map = dataset.images[pair.map_image];
    const cv::Mat& view = dataset.images[pair.view_image];
    if (!map.empty() && !view.empty() && map.rows != view.rows)
      throw Error((dataset.folder / "pairs.csv").string() + ": line " + std::to_string(pair.line) +
                  ": map and view images differ in height; expected images of one camera");
  }
}

}  // namespace bearnav::bench
