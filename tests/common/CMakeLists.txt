rb_test(common_test
  SOURCES json_strict_test.cc rng_test.cc pose_test.cc image_test.cc image_evidence_test.cc
          enum_names_test.cc error_test.cc exit_code_test.cc hash_test.cc profile_label_test.cc
          provenance_test.cc output_files_test.cc
  DEPS rb::common)
