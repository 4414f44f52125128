// cellmate/io/scenario_schema.hpp — the scenario file's schema as data: every section, every key with its type,
// unit, default, allowed values and whether it is required.
//
// The loader (scenario.cpp) takes its allowed and required keys and its enum names from this table, so the
// reference that scenario_reference_markdown() prints (docs/scenario_reference.md) cannot drift from what the
// loader accepts.
#pragma once

#include <string>
#include <string_view>
#include <vector>

namespace cellmate::io {

/// The names the loader accepts for each enum, in the enum's order (index = enumerator value).
const std::vector<std::string_view>& cell_names();             ///< CellType
const std::vector<std::string_view>& object_kind_names();      ///< ObjectKind
const std::vector<std::string_view>& dictionary_names();       ///< MarkerDictionary
const std::vector<std::string_view>& sensor_kind_names();      ///< SensorKind
const std::vector<std::string_view>& action_names();           ///< ActionType
const std::vector<std::string_view>& fault_kind_names();       ///< FaultKind
const std::vector<std::string_view>& noise_type_names();       ///< NoiseType
const std::vector<std::string_view>& control_mode_names();     ///< ControlMode
const std::vector<std::string_view>& item_shape_names();       ///< ItemShape
const std::vector<std::string_view>& hand_names();             ///< HumanAction::hand
const std::vector<std::string_view>& camera_renderer_names();  ///< CameraRendering
const std::vector<std::string_view>& place_mode_names();       ///< PlaceMode

/// One key of a map in the scenario file.
struct KeySpec {
  std::string name;
  std::string type;                       ///< as the reference shows it: number, string, bool, [x, y, z], pose, …
  std::string unit;                       ///< SI unit, or empty
  std::string default_text;               ///< empty: no default (required, or absent means unset)
  std::vector<std::string_view> choices;  ///< the accepted values of an enum key; empty otherwise
  bool required = false;                  ///< in every map of its section (kind-dependent needs are in `applies`)
  std::string applies;                    ///< which kinds the key applies to or needs it, empty: all
  std::string doc;                        ///< one line
};

/// The maps of a scenario file; each is one SectionSpec.
enum class Section {
  kScenario,
  kPose,
  kRobot,
  kServo,
  kObject,
  kRzeppa,
  kZone,
  kSensor,
  kNoise,
  kIntrinsics,
  kHuman,
  kHumanRandomize,
  kAvatar,
  kAction,
  kRandomize,
  kFault
};

struct SectionSpec {
  Section id;
  std::string name;  ///< short name (reference heading)
  std::string what;  ///< how the loader's messages name one such map ("a robot")
  std::string path;  ///< where it is in the file ("robots[]")
  std::string doc;
  std::vector<KeySpec> keys;
  std::vector<std::string_view> allowed;   ///< the keys' names, in order
  std::vector<std::string_view> required;  ///< the required keys' names, in order
  const KeySpec* key(std::string_view name) const;
};

/// What an action type does and the keys it needs (in the order the loader reports them missing).
struct ActionTypeSpec {
  std::string_view name;
  std::vector<std::string_view> needs;
  std::string doc;
};

/// What a fault kind does to its target and what its magnitude means.
struct FaultKindSpec {
  std::string_view name;
  std::string target;
  std::string magnitude;
};

/// Every section, in the order of the reference.
const std::vector<SectionSpec>& scenario_schema();
const SectionSpec& schema_section(Section s);
/// Per action type, indexed by ActionType.
const std::vector<ActionTypeSpec>& action_type_specs();
/// Per fault kind, indexed by FaultKind.
const std::vector<FaultKindSpec>& fault_kind_specs();

/// The scenario reference (docs/scenario_reference.md), generated from the tables above.
std::string scenario_reference_markdown();

}  // namespace cellmate::io
