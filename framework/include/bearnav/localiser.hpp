#pragma once
#include <cstddef>
#include <memory>
#include <opencv2/core.hpp>
#include <optional>

#include "bearnav/map.hpp"
#include "bearnav/pipeline.hpp"
#include "bearnav/plugin.hpp"

namespace bearnav {

// Where a repeat's local maps come from: the map as opened, or, in a repeat that learns, the
// features the earlier traversals left in them.
class BEARNAV_API LocalMapSource {
 public:
  virtual ~LocalMapSource();
  // Throws Error when the local map cannot be read.
  virtual std::shared_ptr<const LocalMap> local_map(std::size_t index) const = 0;
};

// What a localiser sees at one step of a repeat. Pointers are valid during the call only.
struct LocaliserInput {
  // Odometric distance along the path in this traversal, before any correction; it may run a
  // little below 0 or past the map's length where the last correction moved the traversal's end.
  double distance = 0.0;
  const Map* map = nullptr;
  // The current view's features, or nullptr when this step has no fresh frame (the camera is late
  // or the repeat does not use vision): the localiser then keeps what it knew.
  const Features* view = nullptr;
  const Aligner* aligner = nullptr;  // aligns the view with a local map of the map
  cv::Size image_size;
  // What the repeat steers by; nullptr: the map's own local maps. A localiser reads local maps
  // through local_map() below, so that what it aligns is what the repeat steers by.
  const LocalMapSource* local_maps = nullptr;

  std::shared_ptr<const LocalMap> local_map(std::size_t index) const {
    return local_maps ? local_maps->local_map(index) : map->local_map(index);
  }
};

// Which local map to steer by and where along the path the robot is.
struct Localisation {
  std::size_t map_index = 0;
  // Metres added to the odometric distance: the repeat replays the profile, picks local maps and
  // ends traversals at distance + correction.
  double correction = 0.0;
  // The view aligned with local_map(map_index) of the input, when the localiser aligned them
  // anyway; the engine then steers by it instead of aligning the pair again.
  std::optional<AlignResult> aligned;
  int maps_compared = 0;  // local maps the view was aligned with in this step
  // Profile metres the repeat replays per metre of the path it drives while the correction
  // takes up an offset the localiser is sure of (0.8: it holds the profile back to make up for
  // a robot found behind); 1 while the correction only follows the localiser's estimate. The
  // repeat then makes the turns of the stretch of profile it replays, not of the distance it
  // drives: a corner replayed at half pace, turned by the distance driven, is turned by twice
  // its angle.
  double replay_pace = 1.0;
  // Metres the robot is to the left of the taught path (right: negative), where this step's view
  // measured it; the repeat then also steers toward the path (RepeatSettings::lateral_lookahead).
  std::optional<double> lateral;
};

// Decides where along the taught path the robot is, in the manner of a Nav2 plugin: one role,
// configured once from its parameters, then called once per repeat step. The paper's choice is
// the local map nearest the odometric distance with no correction (plugin "odometry").
class BEARNAV_API Localiser : public Plugin {
 public:
  ~Localiser() override;
  // Throws Error when a local map cannot be read.
  virtual Localisation localise(const LocaliserInput& input) = 0;
  // Forgets every earlier step: the next localise() belongs to a new repeat.
  virtual void reset() = 0;
  // Where a path that ends where it began closes: the distance along it at which the robot is
  // back at the first local map's place, so that a repeat ends each loop there and begins the next
  // from the first local map. Nothing for a path that does not close, or where the localiser
  // cannot tell: loops then end where the operator stopped (Map::repeat_length()). Called once
  // per repeat, after reset(), with no view. Throws Error when a local map cannot be read.
  virtual std::optional<double> closes_at(const LocaliserInput& input);
};

}  // namespace bearnav
