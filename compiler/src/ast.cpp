#include "natmo/compiler/ast.hpp"

#include <numbers>

namespace natmo::ast {

const char* unit_name(Unit unit) {
  switch (unit) {
    case Unit::kNone:
      return "";
    case Unit::kRad:
      return "rad";
    case Unit::kDeg:
      return "deg";
    case Unit::kM:
      return "m";
    case Unit::kCm:
      return "cm";
    case Unit::kMm:
      return "mm";
    case Unit::kS:
      return "s";
    case Unit::kMs:
      return "ms";
    case Unit::kJ:
      return "J";
    case Unit::kNm:
      return "Nm";
    case Unit::kN:
      return "N";
    case Unit::kKg:
      return "kg";
  }
  return "";
}

Dimension unit_dimension(Unit unit) {
  switch (unit) {
    case Unit::kNone:
      return Dimension::kNone;
    case Unit::kRad:
    case Unit::kDeg:
      return Dimension::kAngle;
    case Unit::kM:
    case Unit::kCm:
    case Unit::kMm:
      return Dimension::kLength;
    case Unit::kS:
    case Unit::kMs:
      return Dimension::kTime;
    case Unit::kJ:
      return Dimension::kEnergy;
    case Unit::kNm:
      return Dimension::kTorque;
    case Unit::kN:
      return Dimension::kForce;
    case Unit::kKg:
      return Dimension::kMass;
  }
  return Dimension::kNone;
}

const char* dimension_name(Dimension dimension) {
  switch (dimension) {
    case Dimension::kNone:
      return "a plain number";
    case Dimension::kAngle:
      return "an angle";
    case Dimension::kLength:
      return "a length";
    case Dimension::kTime:
      return "a time";
    case Dimension::kEnergy:
      return "an energy";
    case Dimension::kTorque:
      return "a torque";
    case Dimension::kForce:
      return "a force";
    case Dimension::kMass:
      return "a mass";
  }
  return "a plain number";
}

double unit_to_si(Unit unit) {
  switch (unit) {
    case Unit::kNone:
    case Unit::kRad:
    case Unit::kM:
    case Unit::kS:
    case Unit::kJ:
    case Unit::kNm:
    case Unit::kN:
    case Unit::kKg:
      return 1.0;
    case Unit::kDeg:
      return std::numbers::pi / 180.0;
    case Unit::kCm:
      return 0.01;
    case Unit::kMm:
    case Unit::kMs:
      return 0.001;
  }
  return 1.0;
}

std::optional<Unit> unit_from_name(const std::string& name) {
  for (Unit unit :
       {Unit::kRad, Unit::kDeg, Unit::kM, Unit::kCm, Unit::kMm, Unit::kS,
        Unit::kMs, Unit::kJ, Unit::kNm, Unit::kN, Unit::kKg}) {
    if (name == unit_name(unit)) return unit;
  }
  return std::nullopt;
}

const char* shape_name(ShapeKind kind) {
  switch (kind) {
    case ShapeKind::kBox:
      return "box";
    case ShapeKind::kSphere:
      return "sphere";
    case ShapeKind::kCylinder:
      return "cylinder";
  }
  return "shape";
}

const ShapeProperty* Shape::find(const std::string& key) const {
  for (const ShapeProperty& property : properties) {
    if (property.key == key) return &property;
  }
  return nullptr;
}

}  // namespace natmo::ast
