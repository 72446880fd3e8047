// video/gst.cpp: GStreamer initialisation, pipeline building, starting and stopping, bus messages, appsrc pushes.
#include "gst.hpp"

#include <mutex>
#include <stdexcept>

namespace prescient::video::detail {

void ensure_gst_initialised() {
  static std::once_flag once;
  static std::string failure;
  std::call_once(once, [] {
    GError* error = nullptr;
    if (!gst_init_check(nullptr, nullptr, &error)) {
      failure = std::string("GStreamer initialisation failed: ") + (error ? error->message : "unknown error");
      if (error) g_error_free(error);
    }
  });
  if (!failure.empty()) throw std::runtime_error(failure);
}

void require_elements(std::initializer_list<const char*> names, const char* what) {
  ensure_gst_initialised();
  for (const char* name : names) {
    GstElementFactory* factory = gst_element_factory_find(name);
    if (!factory) {
      throw std::runtime_error(std::string(what) + ": GStreamer element '" + name +
                               "' is missing (install gstreamer1.0-plugins-base and gstreamer1.0-plugins-good)");
    }
    gst_object_unref(factory);
  }
}

GstElement* launch(const std::string& description, const char* what) {
  ensure_gst_initialised();
  GError* error = nullptr;
  GstElement* pipeline = gst_parse_launch_full(description.c_str(), nullptr, GST_PARSE_FLAG_FATAL_ERRORS, &error);
  if (error || !pipeline) {
    const std::string message = error ? error->message : "unknown error";
    if (error) g_error_free(error);
    if (pipeline) gst_object_unref(pipeline);
    throw std::runtime_error(std::string(what) + ": cannot build the pipeline '" + description + "': " + message);
  }
  return pipeline;
}

GstElement* element(GstElement* pipeline, const char* name, const char* what) {
  GstElement* e = gst_bin_get_by_name(GST_BIN(pipeline), name);
  if (!e) throw std::runtime_error(std::string(what) + ": the pipeline has no element '" + name + "'");
  return e;
}

namespace {

std::string describe(GstMessage* message, bool is_error) {
  GError* error = nullptr;
  gchar* debug = nullptr;
  if (is_error) {
    gst_message_parse_error(message, &error, &debug);
  } else {
    gst_message_parse_warning(message, &error, &debug);
  }
  std::string text = GST_OBJECT_NAME(GST_MESSAGE_SRC(message));
  text += ": ";
  text += error ? error->message : "unknown";
  if (debug) {
    text += " (";
    text += debug;
    text += ")";
  }
  if (error) g_error_free(error);
  g_free(debug);
  return text;
}

}  // namespace

BusMessage pop_bus(GstElement* pipeline, std::chrono::nanoseconds timeout) {
  GstBus* bus = gst_element_get_bus(pipeline);
  const auto types = static_cast<GstMessageType>(GST_MESSAGE_ERROR | GST_MESSAGE_WARNING | GST_MESSAGE_EOS);
  GstMessage* message = timeout.count() > 0
                            ? gst_bus_timed_pop_filtered(bus, static_cast<GstClockTime>(timeout.count()), types)
                            : gst_bus_pop_filtered(bus, types);
  gst_object_unref(bus);
  BusMessage out;
  if (!message) return out;
  switch (GST_MESSAGE_TYPE(message)) {
    case GST_MESSAGE_ERROR:
      out.kind = BusMessage::kError;
      out.text = describe(message, true);
      break;
    case GST_MESSAGE_WARNING:
      out.kind = BusMessage::kWarning;
      out.text = describe(message, false);
      break;
    default:
      out.kind = BusMessage::kEos;
      break;
  }
  gst_message_unref(message);
  return out;
}

void play(GstElement* pipeline, const char* what) {
  // a live pipeline, or one waiting for its first buffer, completes PLAYING asynchronously: only a refused state
  // change fails here, later errors arrive on the bus
  if (gst_element_set_state(pipeline, GST_STATE_PLAYING) == GST_STATE_CHANGE_FAILURE) {
    const BusMessage m = pop_bus(pipeline);
    gst_element_set_state(pipeline, GST_STATE_NULL);
    throw std::runtime_error(std::string(what) + ": the pipeline does not start" +
                             (m.text.empty() ? std::string() : ": " + m.text));
  }
}

void stop(GstElement* pipeline) { gst_element_set_state(pipeline, GST_STATE_NULL); }

GstFlowReturn push_copy(GstElement* src, std::span<const std::uint8_t> bytes, GstClockTime pts,
                        GstClockTime duration) {
  GstBuffer* buffer = gst_buffer_new_allocate(nullptr, bytes.size(), nullptr);
  gst_buffer_fill(buffer, 0, bytes.data(), bytes.size());
  GST_BUFFER_PTS(buffer) = pts;
  GST_BUFFER_DURATION(buffer) = duration;
  GstFlowReturn ret = GST_FLOW_OK;
  // the action signal takes its own reference
  g_signal_emit_by_name(src, "push-buffer", buffer, &ret);
  gst_buffer_unref(buffer);
  return ret;
}

std::int64_t steady_now_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

}  // namespace prescient::video::detail
