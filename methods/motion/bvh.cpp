#include "methods/motion/bvh.h"

#include <charconv>
#include <cmath>
#include <optional>

#include "sim/util/atomic_file.h"
#include "sim/util/error.h"

namespace rfb::motion {
namespace {

constexpr int kMaxJoints = 10000;
constexpr int kMaxChannelsPerJoint = 64;
constexpr long long kMaxFrames = 50'000'000;

struct Token {
  std::string_view text;
  int line = 0;
};

bool IsSpace(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\n' || c == '\v' || c == '\f'; }

// A cursor over the text that yields whitespace-separated tokens ('{' and '}' always stand alone)
// and counts lines.
class Cursor {
 public:
  Cursor(std::string_view text, const std::string& source) : text_(text), source_(source) {}

  std::optional<Token> Next() {
    SkipSpace();
    if (pos_ >= text_.size()) return std::nullopt;
    const size_t start = pos_;
    if (text_[pos_] == '{' || text_[pos_] == '}') {
      ++pos_;
    } else {
      while (pos_ < text_.size() && !IsSpace(text_[pos_]) && text_[pos_] != '{' && text_[pos_] != '}') ++pos_;
    }
    last_token_line_ = line_;
    return Token{text_.substr(start, pos_ - start), line_};
  }

  std::optional<Token> Peek() {
    const size_t saved_pos = pos_;
    const int saved_line = line_, saved_last = last_token_line_;
    auto token = Next();
    pos_ = saved_pos;
    line_ = saved_line;
    last_token_line_ = saved_last;
    return token;
  }

  // The next token; an InputError naming `what` at end of input.
  Token Expect(const char* what) {
    auto token = Next();
    if (!token) Fail(last_token_line_, std::string("unexpected end of file, expected ") + what);
    return *token;
  }

  void ExpectWord(std::string_view word) {
    Token token = Expect(std::string(word).c_str());
    if (token.text != word) {
      Fail(token.line, "expected '" + std::string(word) + "', found '" + std::string(token.text) + "'");
    }
  }

  double ExpectNumber(const char* what) {
    Token token = Expect(what);
    return ParseNumber(token, what);
  }

  // The rest of the current line (after the last token read), and moves to the next line.
  // Returns false at end of input.
  bool NextLine(std::string_view* line, int* line_number) {
    if (pos_ >= text_.size()) return false;
    const size_t end = text_.find('\n', pos_);
    const size_t stop = end == std::string_view::npos ? text_.size() : end;
    *line = text_.substr(pos_, stop - pos_);
    *line_number = line_;
    pos_ = end == std::string_view::npos ? text_.size() : end + 1;
    if (end != std::string_view::npos) ++line_;
    return true;
  }

  double ParseNumber(const Token& token, const char* what) const {
    double value = 0.0;
    const char* first = token.text.data();
    const char* last = first + token.text.size();
    if (first != last && *first == '+') ++first;
    auto result = std::from_chars(first, last, value);
    if (result.ec != std::errc() || result.ptr != last) {
      Fail(token.line, std::string("expected a number for ") + what + ", found '" + std::string(token.text) + "'");
    }
    if (!std::isfinite(value)) {
      Fail(token.line, std::string("expected a finite number for ") + what + ", found '" +
                           std::string(token.text) + "'");
    }
    return value;
  }

  int line() const { return line_; }
  int last_token_line() const { return last_token_line_; }
  [[noreturn]] void Fail(int line, const std::string& message) const { ThrowInputError(source_, line, message); }

 private:
  void SkipSpace() {
    while (pos_ < text_.size() && IsSpace(text_[pos_])) {
      if (text_[pos_] == '\n') ++line_;
      ++pos_;
    }
  }

  std::string_view text_;
  const std::string& source_;
  size_t pos_ = 0;
  int line_ = 1;
  int last_token_line_ = 0;  // for errors at the end of the input
};

std::optional<BvhChannel> ChannelFromName(std::string_view name) {
  if (name == "Xposition") return BvhChannel::kXposition;
  if (name == "Yposition") return BvhChannel::kYposition;
  if (name == "Zposition") return BvhChannel::kZposition;
  if (name == "Xrotation") return BvhChannel::kXrotation;
  if (name == "Yrotation") return BvhChannel::kYrotation;
  if (name == "Zrotation") return BvhChannel::kZrotation;
  return std::nullopt;
}

// Joint names may contain spaces in some exports: the name is every token up to '{' on its line.
std::string ReadName(Cursor& cursor, int keyword_line) {
  std::string name;
  while (true) {
    auto next = cursor.Peek();
    if (!next || next->line != keyword_line || next->text == "{") break;
    cursor.Next();
    if (!name.empty()) name += ' ';
    name += next->text;
  }
  if (name.empty()) cursor.Fail(keyword_line, "expected a joint name");
  return name;
}

// Parses one ROOT ... { ... } hierarchy (the ROOT keyword already read); appends to joints.
void ParseHierarchy(Cursor& cursor, int root_line, std::vector<BvhJoint>& joints, int& channel_count) {
  std::vector<int> stack;
  std::vector<bool> has_offset;
  auto open_node = [&](std::string name, bool end_site, int line) {
    if (static_cast<int>(joints.size()) >= kMaxJoints) cursor.Fail(line, "too many joints (more than 10000)");
    BvhJoint joint;
    joint.name = std::move(name);
    joint.parent = stack.empty() ? -1 : stack.back();
    joint.end_site = end_site;
    joint.line = line;
    joint.first_channel = channel_count;
    joints.push_back(std::move(joint));
    cursor.ExpectWord("{");
    stack.push_back(static_cast<int>(joints.size()) - 1);
    has_offset.push_back(false);
  };
  open_node(ReadName(cursor, root_line), false, root_line);

  while (!stack.empty()) {
    Token token = cursor.Expect("OFFSET, CHANNELS, JOINT, End Site or '}'");
    BvhJoint& current = joints[stack.back()];
    if (token.text == "OFFSET") {
      if (has_offset.back()) cursor.Fail(token.line, "second OFFSET in joint '" + current.name + "'");
      for (int axis = 0; axis < 3; ++axis) current.offset[axis] = cursor.ExpectNumber("OFFSET");
      has_offset.back() = true;
    } else if (token.text == "CHANNELS") {
      if (current.end_site) cursor.Fail(token.line, "an End Site has no CHANNELS");
      if (!current.channels.empty()) cursor.Fail(token.line, "second CHANNELS in joint '" + current.name + "'");
      Token count_token = cursor.Expect("the channel count");
      const double count = cursor.ParseNumber(count_token, "the channel count");
      if (count < 0 || count > kMaxChannelsPerJoint || count != std::floor(count)) {
        cursor.Fail(count_token.line, "expected a channel count from 0 to 64, found '" +
                                          std::string(count_token.text) + "'");
      }
      bool seen_position[3] = {false, false, false};
      for (int i = 0; i < static_cast<int>(count); ++i) {
        Token name = cursor.Expect("a channel name");
        auto channel = ChannelFromName(name.text);
        if (!channel) {
          cursor.Fail(name.line, "unknown channel '" + std::string(name.text) +
                                     "', expected Xposition, Yposition, Zposition, Xrotation, Yrotation or "
                                     "Zrotation");
        }
        const int index = static_cast<int>(*channel);
        if (index < 3) {
          if (seen_position[index]) cursor.Fail(name.line, "channel '" + std::string(name.text) + "' listed twice");
          seen_position[index] = true;
        }
        current.channels.push_back(*channel);
      }
      current.first_channel = channel_count;
      channel_count += static_cast<int>(count);
    } else if (token.text == "JOINT") {
      if (current.end_site) cursor.Fail(token.line, "an End Site cannot have child joints");
      open_node(ReadName(cursor, token.line), false, token.line);
    } else if (token.text == "End") {
      if (current.end_site) cursor.Fail(token.line, "an End Site cannot have an End Site");
      cursor.ExpectWord("Site");
      open_node(current.name + "_End", true, token.line);
    } else if (token.text == "}") {
      if (!has_offset.back()) {
        cursor.Fail(token.line, "joint '" + joints[stack.back()].name + "' (line " +
                                    std::to_string(joints[stack.back()].line) + ") has no OFFSET");
      }
      stack.pop_back();
      has_offset.pop_back();
    } else {
      cursor.Fail(token.line, "expected OFFSET, CHANNELS, JOINT, End Site or '}', found '" +
                                  std::string(token.text) + "'");
    }
  }
}

void ParseMotion(Cursor& cursor, int channel_count, BvhClip& clip) {
  Token frames_word = cursor.Expect("'Frames:'");
  if (frames_word.text != "Frames:") {
    cursor.Fail(frames_word.line, "expected 'Frames:', found '" + std::string(frames_word.text) + "'");
  }
  Token frames_token = cursor.Expect("the frame count");
  const double frames_value = cursor.ParseNumber(frames_token, "Frames");
  if (frames_value < 0 || frames_value > kMaxFrames || frames_value != std::floor(frames_value)) {
    cursor.Fail(frames_token.line, "expected a frame count from 0 to 50000000, found '" +
                                       std::string(frames_token.text) + "'");
  }
  const long long frames = static_cast<long long>(frames_value);
  cursor.ExpectWord("Frame");
  cursor.ExpectWord("Time:");
  Token time_token = cursor.Expect("the frame time");
  clip.frame_time_s = cursor.ParseNumber(time_token, "Frame Time");
  if (!(clip.frame_time_s > 1e-6) || clip.frame_time_s > 10.0) {
    cursor.Fail(time_token.line, "expected a frame time in seconds between 1e-6 and 10, found '" +
                                     std::string(time_token.text) + "'");
  }
  std::string_view rest_of_line;
  int line_number = 0;
  cursor.NextLine(&rest_of_line, &line_number);  // the remainder of the "Frame Time" line
  {
    Cursor rest(rest_of_line, clip.source);
    if (auto extra = rest.Next()) {
      cursor.Fail(line_number, "unexpected '" + std::string(extra->text) + "' after the frame time");
    }
  }

  std::vector<double> values;
  const size_t expected_values = static_cast<size_t>(frames) * static_cast<size_t>(channel_count);
  values.reserve(std::min<size_t>(expected_values, 1 << 24));
  long long frames_read = 0;
  while (cursor.NextLine(&rest_of_line, &line_number)) {
    Cursor line_cursor(rest_of_line, clip.source);
    auto first = line_cursor.Peek();
    if (!first) continue;  // blank line
    if (frames_read == frames) {
      cursor.Fail(line_number, "more frame lines than 'Frames: " + std::to_string(frames) + "'");
    }
    int count = 0;
    while (auto token = line_cursor.Next()) {
      ++count;
      if (count > channel_count) break;
      token->line = line_number;
      values.push_back(cursor.ParseNumber(*token, "a channel value"));
    }
    if (count != channel_count) {
      // Count the rest of the line for the message.
      while (line_cursor.Next()) ++count;
      cursor.Fail(line_number, "frame " + std::to_string(frames_read + 1) + " has " + std::to_string(count) +
                                   " values, expected " + std::to_string(channel_count) +
                                   " (one per channel of the hierarchy)");
    }
    ++frames_read;
  }
  if (frames_read != frames) {
    cursor.Fail(line_number, "expected " + std::to_string(frames) + " frames ('Frames:' on line " +
                                 std::to_string(frames_token.line) + "), found " + std::to_string(frames_read));
  }
  clip.values = BvhMatrix(frames, channel_count);
  if (expected_values > 0) std::copy(values.begin(), values.end(), clip.values.data());
}

Eigen::Quaterniond AxisRotation(BvhChannel channel, double degrees) {
  const double radians = degrees * M_PI / 180.0;
  switch (channel) {
    case BvhChannel::kXrotation:
      return Eigen::Quaterniond(Eigen::AngleAxisd(radians, Eigen::Vector3d::UnitX()));
    case BvhChannel::kYrotation:
      return Eigen::Quaterniond(Eigen::AngleAxisd(radians, Eigen::Vector3d::UnitY()));
    default:
      return Eigen::Quaterniond(Eigen::AngleAxisd(radians, Eigen::Vector3d::UnitZ()));
  }
}

}  // namespace

const char* ToString(BvhChannel channel) {
  switch (channel) {
    case BvhChannel::kXposition: return "Xposition";
    case BvhChannel::kYposition: return "Yposition";
    case BvhChannel::kZposition: return "Zposition";
    case BvhChannel::kXrotation: return "Xrotation";
    case BvhChannel::kYrotation: return "Yrotation";
    case BvhChannel::kZrotation: return "Zrotation";
  }
  return "?";
}

int BvhClip::FindJoint(const std::string& name) const {
  for (size_t i = 0; i < joints.size(); ++i)
    if (joints[i].name == name) return static_cast<int>(i);
  return -1;
}

BvhClip ParseBvh(std::string_view text, const std::string& source) {
  BvhClip clip;
  clip.source = source;
  Cursor cursor(text, clip.source);
  Token first = cursor.Expect("HIERARCHY");
  if (first.text != "HIERARCHY") {
    cursor.Fail(first.line, "expected 'HIERARCHY' at the start of a BVH file, found '" + std::string(first.text) + "'");
  }
  int channel_count = 0;
  int roots = 0;
  while (true) {
    auto token = cursor.Next();
    if (!token) {
      cursor.Fail(cursor.last_token_line(), roots == 0 ? "expected ROOT after HIERARCHY"
                                            : "expected a MOTION section after the hierarchy, found end of file");
    }
    if (token->text == "ROOT") {
      ParseHierarchy(cursor, token->line, clip.joints, channel_count);
      ++roots;
    } else if (token->text == "MOTION") {
      if (roots == 0) cursor.Fail(token->line, "expected ROOT before MOTION");
      break;
    } else {
      cursor.Fail(token->line, std::string(roots == 0 ? "expected ROOT" : "expected ROOT or a MOTION section") +
                                   ", found '" + std::string(token->text) + "'");
    }
  }
  ParseMotion(cursor, channel_count, clip);
  return clip;
}

BvhClip ReadBvhFile(const std::string& path) { return ParseBvh(ReadFileToString(path), path); }

std::vector<BvhLocalTransform> BvhLocalTransforms(const BvhClip& clip, int frame) {
  std::vector<BvhLocalTransform> locals(clip.joints.size());
  const double* row = clip.values.row(frame).data();
  for (size_t j = 0; j < clip.joints.size(); ++j) {
    const BvhJoint& joint = clip.joints[j];
    BvhLocalTransform& local = locals[j];
    local.translation = joint.offset;
    for (size_t c = 0; c < joint.channels.size(); ++c) {
      const BvhChannel channel = joint.channels[c];
      const double value = row[joint.first_channel + static_cast<int>(c)];
      const int index = static_cast<int>(channel);
      if (index < 3) {
        local.translation[index] = value;
      } else {
        local.rotation = local.rotation * AxisRotation(channel, value);
      }
    }
  }
  return locals;
}

Eigen::Matrix<double, 1, Eigen::Dynamic> BvhForwardKinematics(const BvhClip& clip,
                                                              const std::vector<BvhLocalTransform>& locals) {
  const size_t n = clip.joints.size();
  std::vector<Eigen::Matrix3d> world_rotation(n);
  Eigen::Matrix<double, 1, Eigen::Dynamic> positions(3 * n);
  for (size_t j = 0; j < n; ++j) {
    const int parent = clip.joints[j].parent;
    const Eigen::Matrix3d local_rotation = locals[j].rotation.normalized().toRotationMatrix();
    if (parent < 0) {
      world_rotation[j] = local_rotation;
      positions.segment<3>(3 * j) = locals[j].translation.transpose();
    } else {
      world_rotation[j] = world_rotation[parent] * local_rotation;
      positions.segment<3>(3 * j) =
          positions.segment<3>(3 * parent) + (world_rotation[parent] * locals[j].translation).transpose();
    }
  }
  return positions;
}

BvhMatrix BvhJointPositions(const BvhClip& clip) {
  BvhMatrix positions(clip.num_frames(), 3 * static_cast<int>(clip.joints.size()));
  for (int f = 0; f < clip.num_frames(); ++f) {
    positions.row(f) = BvhForwardKinematics(clip, BvhLocalTransforms(clip, f));
  }
  return positions;
}

BvhMatrix BvhJointPositionsResampled(const BvhClip& clip, double fps) {
  if (clip.num_frames() == 0) return BvhMatrix(0, 3 * static_cast<int>(clip.joints.size()));
  const double duration_s = (clip.num_frames() - 1) * clip.frame_time_s;
  // Frame times are often rounded in the file (0.0333333 for 30 fps): an output frame up to
  // 1e-3 of a frame past the end still counts (it samples the last source frame).
  const int out_frames = static_cast<int>(std::floor(duration_s * fps + 1e-3)) + 1;
  BvhMatrix positions(out_frames, 3 * static_cast<int>(clip.joints.size()));
  std::vector<BvhLocalTransform> blended(clip.joints.size());
  for (int k = 0; k < out_frames; ++k) {
    const double source_index = k / fps / clip.frame_time_s;
    const int i0 = std::min(static_cast<int>(std::floor(source_index + 1e-9)), clip.num_frames() - 1);
    const int i1 = std::min(i0 + 1, clip.num_frames() - 1);
    const double alpha = std::clamp(source_index - i0, 0.0, 1.0);
    const auto a = BvhLocalTransforms(clip, i0);
    if (i1 == i0 || alpha < 1e-12) {
      positions.row(k) = BvhForwardKinematics(clip, a);
      continue;
    }
    const auto b = BvhLocalTransforms(clip, i1);
    for (size_t j = 0; j < blended.size(); ++j) {
      blended[j].translation = (1.0 - alpha) * a[j].translation + alpha * b[j].translation;
      blended[j].rotation = a[j].rotation.slerp(alpha, b[j].rotation);  // Eigen's slerp takes the short way
    }
    positions.row(k) = BvhForwardKinematics(clip, blended);
  }
  return positions;
}

}  // namespace rfb::motion
