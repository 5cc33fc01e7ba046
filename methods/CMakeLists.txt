rfb_library(rfb_motion DIRS motion DEPS rfb_util rfb_metrics Eigen3::Eigen PkgConfig::LIBZIP)
# GMR-style retargeting of human motion to G1 references (kinematics only) and their files (sim/env reference clips).
rfb_library(rfb_retarget DIRS retarget DEPS rfb_sim rfb_engines rfb_motion rfb_metrics)
# PP-Opt: the plausibility reward terms of the tracking environment (bench/metrics' r_sk, r_fl, r_pen).
rfb_library(rfb_ppopt DIRS ppopt DEPS rfb_engines rfb_metrics)
# The resumable training state and loop every trainer shares (plain types, no torch).
rfb_library(rfb_training DIRS training DEPS rfb_util nlohmann_json::nlohmann_json)
if(RFB_WITH_TORCH)
  # The torch side of the training state (model and optimizer in the state file), shared by the torch trainers.
  rfb_library(rfb_training_torch DIRS training/torch DEPS rfb_training ${TORCH_LIBRARIES})
  # The learned parts; their headers expose plain types, only their .cpp files include torch.
  rfb_library(rfb_evaluator DIRS evaluator DEPS rfb_motion rfb_training rfb_training_torch ${TORCH_LIBRARIES})
  rfb_library(rfb_tracker DIRS tracker DEPS rfb_engines rfb_motion rfb_retarget rfb_metrics rfb_ppopt rfb_training rfb_training_torch ${TORCH_LIBRARIES})
  # The generator reads the evaluator's word-vector files and records its training clips as the
  # evaluator does (training_record.h); it shares no weights with it.
  rfb_library(rfb_generator DIRS generator DEPS rfb_motion rfb_training rfb_training_torch rfb_evaluator ${TORCH_LIBRARIES})
endif()
