#include "replanbench/loop/options.h"

#include "replanbench/common/enum_names.h"

namespace replanbench::loop {

constexpr auto kAfterFailureNames = std::to_array<EnumName<AfterFailure>>(
    {{AfterFailure::kEndEpisode, "end_episode"}, {AfterFailure::kContinue, "continue"}});
static_assert(CoversEnum(kAfterFailureNames));

const char* AfterFailureName(AfterFailure a) { return NameOf(kAfterFailureNames, a); }

std::optional<AfterFailure> ParseAfterFailure(std::string_view s) {
  return ParseName(kAfterFailureNames, s);
}

constexpr auto kUnexecutableNames = std::to_array<EnumName<Unexecutable>>(
    {{Unexecutable::kNoOp, "no_op"}, {Unexecutable::kFailStep, "fail_step"}});
static_assert(CoversEnum(kUnexecutableNames));

const char* UnexecutableName(Unexecutable u) { return NameOf(kUnexecutableNames, u); }

std::optional<Unexecutable> ParseUnexecutable(std::string_view s) {
  return ParseName(kUnexecutableNames, s);
}

constexpr auto kBeforeImageNames =
    std::to_array<EnumName<BeforeImage>>({{BeforeImage::kReplace, "replace"},
                                          {BeforeImage::kKeepInitial, "keep_initial"},
                                          {BeforeImage::kInitialOnly, "initial_only"}});
static_assert(CoversEnum(kBeforeImageNames));

const char* BeforeImageName(BeforeImage b) { return NameOf(kBeforeImageNames, b); }

std::optional<BeforeImage> ParseBeforeImage(std::string_view s) {
  return ParseName(kBeforeImageNames, s);
}

constexpr auto kSecondViewNames =
    std::to_array<EnumName<SecondView>>({{SecondView::kNone, "none"}, {SecondView::kHead, "head"}});
static_assert(CoversEnum(kSecondViewNames));

const char* SecondViewName(SecondView v) { return NameOf(kSecondViewNames, v); }

std::optional<SecondView> ParseSecondView(std::string_view s) {
  return ParseName(kSecondViewNames, s);
}

nlohmann::json ToJson(const LoopOptions& o) {
  nlohmann::json j{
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
  // written only when on, so that the runs made before the option existed read the same
  if (o.external_grip_measurements) j["external_grip_measurements"] = true;
  // written only when set, so the runs without it keep their configuration text
  if (o.second_view != SecondView::kNone) j["second_view"] = SecondViewName(o.second_view);
  return j;
}

}  // namespace replanbench::loop
