// The viewer's ImGui panel (scene list, formula, parameters, method, quality,
// statistics) and the HUD in the corner. Edits go through the Viewer's
// apply_* functions; errors come back from the render worker's SurfaceEditor.
#include <imgui.h>
#include <imgui_stdlib.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>

#include "viewer/viewer.h"

namespace beamcast::viewer {

namespace {
const ImVec4 kErrorColour(1.0f, 0.45f, 0.4f, 1.0f);
const ImVec4 kBusyColour(1.0f, 0.85f, 0.4f, 1.0f);
const ImVec4 kDimColour(0.65f, 0.65f, 0.65f, 1.0f);
// The panel's width in pixels: room for a formula of ~45 characters and the
// slider labels at ImGui's default 13-pixel font.
constexpr float kPanelWidth = 340.0f;
constexpr float kMargin = 8.0f;

const char* stage_name(Stage s) {
  switch (s) {
    case Stage::Preview: return "preview";
    case Stage::Full1: return "refining";
    case Stage::Full: return "full quality";
  }
  return "?";
}
}  // namespace

void Viewer::draw_scene_section() {
  if (!ImGui::CollapsingHeader("Scene", ImGuiTreeNodeFlags_DefaultOpen)) return;
  std::string current = scene_path_.empty() ? "(built-in torus)" : std::filesystem::path(scene_path_).filename().string();
  ImGui::SetNextItemWidth(-1);
  if (ImGui::BeginCombo("##scene", current.c_str())) {
    for (const std::string& path : scene_list_) {
      std::string name = std::filesystem::path(path).filename().string();
      if (ImGui::Selectable(name.c_str(), path == scene_path_)) load_scene_file(path, false);
    }
    ImGui::EndCombo();
  }
  if (!scene_path_.empty()) ImGui::TextColored(kDimColour, "watching %s for changes", scene_path_.c_str());
  if (!scene_error_.empty()) {
    ImGui::PushTextWrapPos(0.0f);
    ImGui::TextColored(kErrorColour, "scene file not loaded (the last good one stays):\n%s", scene_error_.c_str());
    ImGui::PopTextWrapPos();
  }
}

void Viewer::draw_surface_section() {
  if (!ImGui::CollapsingHeader("Surface", ImGuiTreeNodeFlags_DefaultOpen)) return;
  ImGui::TextColored(kDimColour, "F(x,y,z) = 0  (Enter or a pause compiles)");
  ImGui::SetNextItemWidth(-1);
  if (ImGui::InputText("##formula", &formula_edit_, ImGuiInputTextFlags_EnterReturnsTrue)) {
    apply_formula();
  } else if (ImGui::IsItemEdited()) {
    formula_pending_ = true;
    formula_edit_time_ = Clock::now();
  }
  SurfaceStatus st = worker_->status();
  if (st.building) {
    ImGui::TextColored(kBusyColour, "building: a CPU preview until it is compiled");
  } else if (st.error) {
    // The formula error's message holds the formula with a caret under the
    // column; the default font is fixed-width, so the caret lines up.
    ImGui::TextColored(kErrorColour, "%s error%s:", st.error->kind == ErrorKind::Parse ? "formula" : "compile",
                       st.error->column > 0 ? (" at column " + std::to_string(st.error->column)).c_str() : "");
    ImGui::PushTextWrapPos(st.error->column > 0 ? -1.0f : 0.0f);
    ImGui::TextColored(kErrorColour, "%s", st.error->message.c_str());
    ImGui::PopTextWrapPos();
    ImGui::TextColored(kDimColour, "showing the last good surface");
  }
  if (!sliders_.empty()) {
    ImGui::Separator();
    ImGui::TextColored(kDimColour, "parameters (live: no compile)");
    for (auto& [name, s] : sliders_) {
      ImGui::SetNextItemWidth(kPanelWidth * 0.6f);
      if (ImGui::SliderFloat(name.c_str(), &s.value, s.lo, s.hi, "%.4g")) apply_params();  // every move
    }
  }
}

// The heat map's switch, and while it is on, its legend: the colour bar of
// the log scale with the numbers at its ends, and the image's minimum, mean
// and maximum interval evaluations per pixel.
void Viewer::draw_heat_section() {
  if (!ImGui::CollapsingHeader("Heat map", ImGuiTreeNodeFlags_DefaultOpen)) return;
  bool on = heat_;
  if (ImGui::Checkbox("work heat map (H)", &on) && on != heat_) toggle_heat();
  if (!heat_) {
    ImGui::SameLine();
    ImGui::TextColored(kDimColour, "interval evaluations per pixel");
    return;
  }
  if (method_ != Method::Beam) {
    ImGui::PushTextWrapPos(0.0f);
    ImGui::TextColored(kBusyColour,
                       "only the beam caster records per-pixel work: the %s method's image is shown shaded "
                       "(M or the Method buttons switch to beam)",
                       method_name(method_));
    ImGui::PopTextWrapPos();
    return;
  }
  if (!last_ || !last_->heat) {
    ImGui::TextColored(kBusyColour, "rendering the work map...");
    return;
  }
  const HeatImage& h = *last_->heat;
  // The colour bar: one horizontal gradient per pair of the ramp's stops.
  // The swapchain is UNORM (presenter.cpp), so ImGui's colours are the
  // ramp's sRGB bytes, as in the image.
  ImDrawList* dl = ImGui::GetWindowDrawList();
  ImVec2 p = ImGui::GetCursorScreenPos();
  float w = ImGui::GetContentRegionAvail().x, bar_h = 14.0f;
  size_t segments = kHeatRamp.size() - 1;
  for (size_t i = 0; i < segments; ++i) {
    auto col = [](const std::array<uint8_t, 3>& c) { return IM_COL32(c[0], c[1], c[2], 255); };
    float x0 = p.x + w * static_cast<float>(i) / segments, x1 = p.x + w * static_cast<float>(i + 1) / segments;
    ImU32 a = col(kHeatRamp[i]), b = col(kHeatRamp[i + 1]);
    dl->AddRectFilledMultiColor(ImVec2(x0, p.y), ImVec2(x1, p.y + bar_h), a, b, b, a);
  }
  ImGui::Dummy(ImVec2(w, bar_h));
  if (h.range.empty()) {
    ImGui::Text("no work recorded");
    return;
  }
  // The scale's ends and its geometric middle under the bar.
  char lo[32], mid[32], hi[32];
  std::snprintf(lo, sizeof lo, "%.3g", h.range.lo);
  std::snprintf(mid, sizeof mid, "%.3g", std::sqrt(static_cast<double>(h.range.lo) * h.range.hi));
  std::snprintf(hi, sizeof hi, "%.3g", h.range.hi);
  float x = ImGui::GetCursorPosX();
  ImGui::TextUnformatted(lo);
  ImGui::SameLine(x + 0.5f * (w - ImGui::CalcTextSize(mid).x));
  ImGui::TextUnformatted(mid);
  ImGui::SameLine(x + w - ImGui::CalcTextSize(hi).x);
  ImGui::TextUnformatted(hi);
  ImGui::TextColored(kDimColour, "interval evaluations per pixel, log scale");
  ImGui::Text("min %.3g  mean %.3g  max %.3g", h.min, h.mean, h.max);
  if (h.min <= 0.0f) ImGui::TextColored(kDimColour, "black: no evaluation (tiles culled: outside the box)");
}

void Viewer::draw_hud() {
  if (!ImGui::CollapsingHeader("Statistics", ImGuiTreeNodeFlags_DefaultOpen)) return;
  if (!last_) {
    ImGui::Text("waiting for the first image...");
    return;
  }
  const RenderStats& s = last_->stats;
  double px = static_cast<double>(s.width) * s.height;
  ImGui::Text("%s, %dx%d, %d beam%s/px: %s", s.method.c_str(), s.width, s.height, s.beams_per_pixel,
              s.beams_per_pixel > 1 ? "s" : "", stage_name(last_->stage));
  ImGui::Text("render %.1f ms wall, %.1f ms device", s.wall_ms, s.device_ms);
  ImGui::Text("evaluations/px: %.2f interval", s.interval_evals / px);
  ImGui::Text("  + %.2f mean-value, %.2f point", s.mean_value_evals / px, s.point_evals / px);
  ImGui::Text("undecided %llu, weak normals %llu (singular %llu)%s", static_cast<unsigned long long>(s.undecided),
              static_cast<unsigned long long>(s.weak_normals), static_cast<unsigned long long>(s.singular),
              s.overflows ? ", QUEUE OVERFLOW" : "");
  ImGui::Text("compile %.0f ms%s", s.compile_ms, s.spirv_from_cache ? " (SPIR-V cached)" : "");
  if (!s.beams_per_level.empty()) {
    std::string levels;
    for (uint64_t b : s.beams_per_level) levels += (levels.empty() ? "" : " ") + std::to_string(b);
    ImGui::PushTextWrapPos(0.0f);
    ImGui::Text("beams cast per level: %s", levels.c_str());
    ImGui::PopTextWrapPos();
    ImGui::Text("samples settled by the probe %llu, pixels searched %llu",
                static_cast<unsigned long long>(s.probe_resolved), static_cast<unsigned long long>(s.fallback_pixels));
  }
  if (ImGui::TreeNode("device time per pass")) {
    if (ImGui::BeginTable("passes", 2, ImGuiTableFlags_RowBg)) {
      for (const vk::PassTime& p : s.passes) {
        ImGui::TableNextRow();
        ImGui::TableNextColumn();
        ImGui::TextUnformatted(p.name.c_str());
        ImGui::TableNextColumn();
        ImGui::Text("%.2f ms", p.device_ms);
      }
      ImGui::EndTable();
    }
    ImGui::TreePop();
  }
}

void Viewer::draw_panel() {
  ImGui::SetNextWindowPos(ImVec2(kMargin, kMargin), ImGuiCond_FirstUseEver);
  // Fixed width, height to fit what is open.
  ImGui::SetNextWindowSizeConstraints(ImVec2(kPanelWidth, 0.0f), ImVec2(kPanelWidth, 1e6f));
  ImGui::SetNextWindowBgAlpha(0.85f);  // the surface shows through a little
  if (ImGui::Begin("beamcast", nullptr, ImGuiWindowFlags_AlwaysAutoResize)) {
    // Frames are drawn only when something changed: the rate over the last
    // second, and the longest recent loop iteration (how long input can wait).
    auto now = Clock::now();
    long drawn = std::count_if(presents_.begin(), presents_.end(),
                               [&](Clock::time_point t) { return now - t < std::chrono::seconds(1); });
    double worst = work_ms_.empty() ? 0.0 : *std::max_element(work_ms_.begin(), work_ms_.end());
    ImGui::Text("ui: %ld frames/s, frame <= %.0f ms, %s", drawn, worst, presenter_->present_mode_name());
    if (worker_->busy()) {
      ImGui::SameLine();
      ImGui::TextColored(kBusyColour, " rendering");
    }
    draw_scene_section();
    draw_surface_section();
    if (ImGui::CollapsingHeader("Method", ImGuiTreeNodeFlags_DefaultOpen)) {
      for (Method m : methods_) {
        if (ImGui::RadioButton(method_name(m), method_ == m) && method_ != m) {
          method_ = m;
          view_changed(false);
        }
        ImGui::SameLine();
      }
      ImGui::NewLine();
      if (ImGui::RadioButton("1 beam/px", bpp_ == 1) && bpp_ != 1) toggle_bpp();
      ImGui::SameLine();
      if (ImGui::RadioButton("4 beams/px", bpp_ == 4) && bpp_ != 4) toggle_bpp();
    }
    draw_heat_section();
    draw_hud();
    if (ImGui::CollapsingHeader("Controls")) {
      ImGui::TextUnformatted(
          "left drag: orbit     right/middle drag: pan\n"
          "wheel: zoom          R: reset camera\n"
          "M: next method       B: 1 / 4 beams per pixel\n"
          "P: screenshot (PNG + EXR)   H: heat map\n"
          "F1 or Tab: hide panel   Esc or Q: quit");
    }
    if (!message_.empty()) {
      ImGui::PushTextWrapPos(0.0f);
      ImGui::TextColored(kDimColour, "%s", message_.c_str());
      ImGui::PopTextWrapPos();
    }
  }
  ImGui::End();
}

}  // namespace beamcast::viewer
