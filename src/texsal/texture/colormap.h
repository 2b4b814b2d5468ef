// Colour maps for heat maps.
#pragma once

#include <array>
#include <cstdint>
#include <string>

namespace texsal {

enum class Colormap { kTurbo, kViridis };

/// Parses "turbo" / "viridis"; throws InvalidInputError otherwise.
Colormap parse_colormap(const std::string& name);

/// sRGB 8-bit colour for t in [0,1] (clamped).
std::array<uint8_t, 3> colormap_rgb(Colormap map, float t);

}  // namespace texsal
