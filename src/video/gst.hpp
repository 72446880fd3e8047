// video/gst.hpp: the GStreamer helpers the video module's pipelines share (private to src/video: the public
// headers hold no GStreamer type).
#pragma once

#include <gst/gst.h>

#include <chrono>
#include <cstdint>
#include <initializer_list>
#include <span>
#include <string>

namespace prescient::video::detail {

// initialises GStreamer once per process (thread-safe); std::runtime_error when gst_init_check fails
void ensure_gst_initialised();

// std::runtime_error "<what>: GStreamer element '<name>' is missing (...)" unless every factory is installed
void require_elements(std::initializer_list<const char*> names, const char* what);

// builds a pipeline from a gst-launch description; std::runtime_error naming the failure
GstElement* launch(const std::string& description, const char* what);

// the pipeline's element called name (a new reference); std::runtime_error when there is none
GstElement* element(GstElement* pipeline, const char* name, const char* what);

// sets the pipeline PLAYING (without waiting for a preroll); std::runtime_error with the bus's error message when
// the state change is refused
void play(GstElement* pipeline, const char* what);

// stops the pipeline (state NULL: its streaming threads have ended when this returns)
void stop(GstElement* pipeline);

// a message on the bus, taken off it without waiting
struct BusMessage {
  enum Kind { kNone, kError, kWarning, kEos } kind = kNone;
  std::string text;  // "<element>: <message> (<debug>)" for errors and warnings
};
// pops the next error, warning or EOS message (kNone when there is none); waits at most timeout (0: no wait)
BusMessage pop_bus(GstElement* pipeline, std::chrono::nanoseconds timeout = std::chrono::nanoseconds(0));

// copies bytes into a new buffer and pushes it into appsrc src with the given timestamps (GST_CLOCK_TIME_NONE
// leaves one unset); returns the flow result
GstFlowReturn push_copy(GstElement* src, std::span<const std::uint8_t> bytes, GstClockTime pts,
                        GstClockTime duration);

// the steady clock [ns]
std::int64_t steady_now_ns();

// bytes of one row of a packed RGB image in GStreamer's layout (rounded up to 4 bytes)
inline int rgb_stride_bytes(int width_px) { return (width_px * 3 + 3) / 4 * 4; }

}  // namespace prescient::video::detail
