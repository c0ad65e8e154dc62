#include "replanbench/loop/options.h"

namespace replanbench::loop {
namespace {

template <class E, std::size_t N>
bool ParseByName(std::string_view s, const E (&values)[N], const char* (*name)(E), E* out) {
  for (E v : values) {
    if (s == name(v)) {
      *out = v;
      return true;
    }
  }
  return false;
}

}  // namespace

const char* CorrectionsName(Corrections c) {
  switch (c) {
    case Corrections::kNone:
      return "none";
    case Corrections::kInternal:
      return "internal";
    case Corrections::kExternal:
      return "external";
    case Corrections::kFull:
      return "full";
  }
  return "?";
}

bool ParseCorrections(std::string_view s, Corrections* out) {
  const Corrections all[] = {Corrections::kNone, Corrections::kInternal, Corrections::kExternal,
                             Corrections::kFull};
  return ParseByName(s, all, CorrectionsName, out);
}

const char* AfterFailureName(AfterFailure a) {
  return a == AfterFailure::kEndEpisode ? "end_episode" : "continue";
}

bool ParseAfterFailure(std::string_view s, AfterFailure* out) {
  const AfterFailure all[] = {AfterFailure::kEndEpisode, AfterFailure::kContinue};
  return ParseByName(s, all, AfterFailureName, out);
}

const char* UnexecutableName(Unexecutable u) {
  return u == Unexecutable::kNoOp ? "no_op" : "fail_step";
}

bool ParseUnexecutable(std::string_view s, Unexecutable* out) {
  const Unexecutable all[] = {Unexecutable::kNoOp, Unexecutable::kFailStep};
  return ParseByName(s, all, UnexecutableName, out);
}

const char* BeforeImageName(BeforeImage b) {
  switch (b) {
    case BeforeImage::kReplace:
      return "replace";
    case BeforeImage::kKeepInitial:
      return "keep_initial";
    case BeforeImage::kInitialOnly:
      return "initial_only";
  }
  return "?";
}

bool ParseBeforeImage(std::string_view s, BeforeImage* out) {
  const BeforeImage all[] = {BeforeImage::kReplace, BeforeImage::kKeepInitial,
                             BeforeImage::kInitialOnly};
  return ParseByName(s, all, BeforeImageName, out);
}

nlohmann::json ToJson(const LoopOptions& o) {
  return nlohmann::json{
      {"corrections", CorrectionsName(o.corrections)},
      {"max_internal_rejections", o.max_internal_rejections},
      {"max_external_failures", o.max_external_failures},
      {"after_failure", AfterFailureName(o.after_failure)},
      {"unexecutable", UnexecutableName(o.unexecutable)},
      {"before_image", BeforeImageName(o.before_image)},
      {"external_sees_history", o.external_sees_history},
      {"annotate_images", o.annotate_images},
      {"shuffle_candidates", o.shuffle_candidates},
      {"occlusion_free_render", o.occlusion_free_render},
  };
}

}  // namespace replanbench::loop
