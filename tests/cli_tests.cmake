# The command-line tests: `crbm data`, and train / generate / predict / demo as one workflow whose
# steps CTest fixtures order. Included by tests/CMakeLists.txt (its variables and folders).
# ---- crbm data -----------------------------------------------------------------------------------
set(CRBM_TEST_DATA ${PROJECT_SOURCE_DIR}/../shared/data)
# Small BVH fixtures of our own (named .in so that no .bvh is tracked beside the shared data).
foreach(fixture small truncated)
  configure_file(data/${fixture}.bvh.in ${CMAKE_CURRENT_BINARY_DIR}/fixtures/${fixture}.bvh COPYONLY)
endforeach()
set(FIXTURES ${CMAKE_CURRENT_BINARY_DIR}/fixtures)
crbm_cli_test(cpu.cli.data_synthetic "cpu;cli"
  "-DARGS=data synthetic -o ${CMAKE_CURRENT_BINARY_DIR}/synthetic --takes 1 --frames 60" -DEXPECT_RC=0
  "-DEXPECT=wrote 5 BVH files")
crbm_cli_test(cpu.cli.data_inspect "cpu;cli"
  "-DARGS=data inspect ${FIXTURES}/small.bvh --json" -DEXPECT_RC=0
  "-DEXPECT=\"joints\": 3, \"end_sites\": 1, \"channels\": 10")
configure_file(data/cells.mat.in ${FIXTURES}/cells.mat COPYONLY)
configure_file(data/fuzz/mat_empty_variable_8tb.mat.in ${FIXTURES}/damaged.mat COPYONLY)
crbm_cli_test(cpu.cli.data_inspect_mat "cpu;cli"
  "-DARGS=data inspect ${FIXTURES}/cells.mat --json" -DEXPECT_RC=0
  "-DEXPECT=\"name\": \"train_data\", \"sequences\": [1-9][0-9]*, \"dim\": [1-9][0-9]*, \"frames\": [1-9]")
# A validation split of a MAT file: every 2nd of its 2 sequences held out; with one kept and one
# held out, --every 3 holds none out and says so.
crbm_cli_test(cpu.cli.data_split "cpu;cli"
  "-DARGS=data split ${FIXTURES}/cells.mat --every 2 -o ${CMAKE_CURRENT_BINARY_DIR}/kept.mat --held-out ${CMAKE_CURRENT_BINARY_DIR}/held.mat"
  -DEXPECT_RC=0 "-DEXPECT=wrote .*kept.mat \\(1 sequence, train_data\\) and .*held.mat \\(1 held out, test_data\\)")
crbm_cli_test(cpu.cli.data_split_none_held "cpu;cli"
  "-DARGS=data split ${FIXTURES}/cells.mat --every 3 -o ${CMAKE_CURRENT_BINARY_DIR}/never.mat --held-out ${CMAKE_CURRENT_BINARY_DIR}/never2.mat"
  -DEXPECT_RC=1 "-DEXPECT=2 sequences, none to hold out with --every 3" -DNO_FILE=${CMAKE_CURRENT_BINARY_DIR}/never.mat)
crbm_cli_test(cpu.cli.data_inspect_damaged_mat "cpu;cli"
  "-DARGS=data inspect ${FIXTURES}/damaged.mat" -DEXPECT_RC=1 "-DEXPECT=damaged.mat: damaged MAT file")
crbm_cli_test(cpu.cli.data_convert "cpu;cli"
  "-DARGS=data convert ${FIXTURES}/small.bvh -o ${CMAKE_CURRENT_BINARY_DIR}/small_rt.bvh"
  -DEXPECT_RC=0 "-DEXPECT=largest joint position error")
crbm_cli_test(cpu.cli.data_bad_bvh "cpu;cli"
  "-DARGS=data convert ${FIXTURES}/truncated.bvh -o ${CMAKE_CURRENT_BINARY_DIR}/never.bvh"
  -DEXPECT_RC=1 "-DEXPECT=truncated.bvh:[0-9]+: .*ends after" -DNO_FILE=${CMAKE_CURRENT_BINARY_DIR}/never.bvh)
crbm_cli_test(cpu.cli.data_bad_fps "cpu;cli"
  "-DARGS=data convert ${FIXTURES}/small.bvh -o ${CMAKE_CURRENT_BINARY_DIR}/never2.bvh --fps 7"
  -DEXPECT_RC=1 "-DEXPECT=whole number" -DNO_FILE=${CMAKE_CURRENT_BINARY_DIR}/never2.bvh)
crbm_cli_test(cpu.cli.data_missing_folder "cpu;cli"
  "-DARGS=data convert ${FIXTURES}/small.bvh -o ${CMAKE_CURRENT_BINARY_DIR}/no/such/dir/x.bvh"
  -DEXPECT_RC=1 "-DEXPECT=does not exist")
foreach(set bandai2-walk/dataset-2_walk_elderly_003.bvh xia-style-bvh/proud_01_000.bvh cmu131-bvh/131_02.bvh
            pymo-bvh/AV_8Walk_Meredith_HVHA_Rep1.bvh bandai1-walk/dataset-1_walk_giant_001.bvh)
  get_filename_component(stem ${set} NAME_WE)
  crbm_cli_test(cpu.cli.data_convert_real.${stem} "cpu;cli;data"
    "-DARGS=data convert ${CRBM_TEST_DATA}/${set} -o ${CMAKE_CURRENT_BINARY_DIR}/${stem}_rt.bvh"
    -DEXPECT_RC=0 "-DEXPECT=error [0-9.]+e-(0[4-9]|[1-9][0-9]) of" -DNEEDS_FILE=${CRBM_TEST_DATA}/${set})
endforeach()

# ---- train / generate / predict / demo: one workflow, steps ordered by CTest fixtures ------------
set(WF ${CMAKE_CURRENT_BINARY_DIR}/workflow)
configure_file(data/damaged.crbm.in ${FIXTURES}/damaged.crbm COPYONLY)
file(MAKE_DIRECTORY ${WF})
function(crbm_workflow_test name setup required)
  crbm_cli_test(cpu.workflow.${name} "cpu;cli;workflow" ${ARGN})
  if(setup)
    set_tests_properties(cpu.workflow.${name} PROPERTIES FIXTURES_SETUP ${setup})
  endif()
  if(required)
    set_tests_properties(cpu.workflow.${name} PROPERTIES FIXTURES_REQUIRED "${required}")
  endif()
endfunction()
set(SMALL_FCRBM "--hidden 40 --order 4 --factors 20 --style-features 8 --init-scale 0.1 --cd 2 --batch 50")
crbm_workflow_test(data wf_data "" "-DARGS=data synthetic -o ${WF}/data --takes 2 --frames 150" -DEXPECT_RC=0)
crbm_workflow_test(train_fcrbm wf_model wf_data
  "-DARGS=train --model fcrbm --data ${WF}/data ${SMALL_FCRBM} --epochs 5 --checkpoint-every 2 -o ${WF}/m.crbm"
  -DEXPECT_RC=0 "-DEXPECT=wrote .*m.crbm \\(fcrbm, 5 epochs")
crbm_workflow_test(resume "" wf_model
  "-DARGS=train --model fcrbm --data ${WF}/data ${SMALL_FCRBM} --epochs 6 --resume ${WF}/m.crbm.ckpt -o ${WF}/m2.crbm"
  -DEXPECT_RC=0 "-DEXPECT=epoch 5/6.*epoch 6/6")
crbm_workflow_test(generate_style "" wf_model
  "-DARGS=generate ${WF}/m.crbm --frames 60 --style brisk -o ${WF}/brisk.bvh --html ${WF}/brisk.html --features ${WF}/brisk.csv"
  -DEXPECT_RC=0 "-DEXPECT=wrote .*brisk.bvh.*wrote .*brisk.html.*wrote .*brisk.csv")
crbm_workflow_test(generate_blend "" wf_model
  "-DARGS=generate ${WF}/m.crbm --frames 40 --blend normal=0.5,tired=0.5 -o ${WF}/blend.bvh" -DEXPECT_RC=0)
crbm_workflow_test(generate_transition "" wf_model
  "-DARGS=generate ${WF}/m.crbm --frames 60 --transition normal@0,brisk@30 --crossfade 10 --streams 2 -o ${WF}/t.bvh --json"
  -DEXPECT_RC=0 "-DEXPECT=\"streams\": 2")
crbm_workflow_test(generate_values "" wf_model
  "-DARGS=generate ${WF}/m.crbm --frames 20 --style-values 0.2,0.2,0.2,0.2,0.2 --features ${WF}/v.csv" -DEXPECT_RC=0)
crbm_workflow_test(generate_init_noise "" wf_model
  "-DARGS=generate ${WF}/m.crbm --frames 20 --gibbs 1 --init-noise 0.5 --features ${WF}/noise.csv" -DEXPECT_RC=0
  "-DEXPECT=wrote .*noise.csv")
crbm_workflow_test(generate_bad_init_noise "" wf_model
  "-DARGS=generate ${WF}/m.crbm --frames 20 --init-noise -0.5 --features ${WF}/never_noise.csv" -DEXPECT_RC=1
  "-DEXPECT=--init-noise must be finite and >= 0" -DNO_FILE=${WF}/never_noise.csv)
crbm_workflow_test(unknown_style "" wf_model
  "-DARGS=generate ${WF}/m.crbm --frames 20 --style sprightly -o ${WF}/never.bvh" -DEXPECT_RC=1
  "-DEXPECT=unknown style 'sprightly'; the model's styles are: bouncy, brisk, normal, stiff, tired"
  -DNO_FILE=${WF}/never.bvh)
crbm_workflow_test(zero_frames "" wf_model
  "-DARGS=generate ${WF}/m.crbm --frames 0 -o ${WF}/never.bvh" -DEXPECT_RC=1 "-DEXPECT=frames must be >= 1"
  -DNO_FILE=${WF}/never.bvh)
crbm_workflow_test(missing_output_folder "" wf_model
  "-DARGS=generate ${WF}/m.crbm --frames 20 -o ${WF}/no/such/folder/x.bvh" -DEXPECT_RC=1 "-DEXPECT=does not exist")
crbm_workflow_test(damaged_model "" ""
  "-DARGS=generate ${FIXTURES}/damaged.crbm --frames 20 -o ${WF}/never.bvh" -DEXPECT_RC=1
  "-DEXPECT=damaged.crbm: not a valid safetensors file" -DNO_FILE=${WF}/never.bvh)
# The foot clean-up: of a take, of generated motion, and its refusals (no file written).
crbm_workflow_test(clean_feet "" wf_data
  "-DARGS=data clean-feet ${WF}/data/synthetic_normal_1.bvh -o ${WF}/normal_clean.bvh --json" -DEXPECT_RC=0
  "-DEXPECT=\"clean_up\": {\"frames_changed\": [0-9]+, \"legs\": \\[{\"ankle\": \"LeftFoot\", \"contacts\": [0-9]+")
crbm_workflow_test(data_smooth "" wf_data
  "-DARGS=data smooth ${WF}/data/synthetic_normal_1.bvh -o ${WF}/normal_smooth.bvh --sigma 0.05" -DEXPECT_RC=0
  "-DEXPECT=wrote .*normal_smooth.bvh: 150 frames smoothed with sigma 0.05 s \\(1.5 frames\\)")
crbm_workflow_test(data_smooth_negative "" wf_data
  "-DARGS=data smooth ${WF}/data/synthetic_normal_1.bvh -o ${WF}/never_smooth.bvh --sigma -1" -DEXPECT_RC=1
  "-DEXPECT=synthetic_normal_1.bvh: the smoothing's sigma must be finite and >= 0 seconds, got -1" -DNO_FILE=${WF}/never_smooth.bvh)
crbm_workflow_test(clean_feet_bad_ankle "" wf_data
  "-DARGS=data clean-feet ${WF}/data/synthetic_normal_1.bvh -o ${WF}/never_clean.bvh --ankles LeftFoot,Tail"
  -DEXPECT_RC=1 "-DEXPECT='Tail' is not a joint" -DNO_FILE=${WF}/never_clean.bvh)
crbm_cli_test(cpu.cli.clean_feet_no_legs "cpu;cli"
  "-DARGS=data clean-feet ${FIXTURES}/small.bvh -o ${CMAKE_CURRENT_BINARY_DIR}/never_clean.bvh"
  -DEXPECT_RC=1 "-DEXPECT=no joint is named like an ankle" -DNO_FILE=${CMAKE_CURRENT_BINARY_DIR}/never_clean.bvh)
crbm_workflow_test(generate_clean_feet "" wf_model
  "-DARGS=generate ${WF}/m.crbm --frames 90 --style normal --clean-feet --contact-blend 0.1 -o ${WF}/normal_gen_clean.bvh"
  -DEXPECT_RC=0 "-DEXPECT=stream 1: clean-up: [0-9]+ of 90 frames changed; LeftFoot: [0-9]+ contacts.*wrote .*normal_gen_clean.bvh")
crbm_workflow_test(generate_clean_feet_json "" wf_model
  "-DARGS=generate ${WF}/m.crbm --frames 60 --style brisk --streams 2 --clean-feet -o ${WF}/brisk_gen_clean.bvh --json"
  -DEXPECT_RC=0 "-DEXPECT=\"streams\": 2, .*\"clean_up\": \\[{\"frames_changed\": [0-9]+, \"legs\": .*}, {\"frames_changed\"")
crbm_workflow_test(generate_cleanup_option_alone "" wf_model
  "-DARGS=generate ${WF}/m.crbm --frames 30 --contact-speed 0.3 -o ${WF}/never_gen.bvh"
  -DEXPECT_RC=1 "-DEXPECT=--contact-speed sets the clean-up: give --clean-feet too" -DNO_FILE=${WF}/never_gen.bvh)
crbm_workflow_test(predict "" wf_model
  "-DARGS=predict ${WF}/m.crbm --data ${WF}/data --chains 2" -DEXPECT_RC=0
  "-DEXPECT=previous frame.*AR\\(4\\).*fcrbm, hiddens off \\(h = 0\\): the dynamic biases alone +[0-9.]+ +[0-9.]+")
crbm_workflow_test(predict_by_feature "" wf_model
  "-DARGS=predict ${WF}/m.crbm --data ${WF}/data --chains 2 --by-feature" -DEXPECT_RC=0
  "-DEXPECT=per dimension, rms \\(normalised units\\): the previous frame, AR\\(n\\), fcrbm, mean of 2 chains\n +dimension +previous +AR\\(n\\) +model +model/AR\n +[A-Za-z_]+\\.forward +[0-9.]+ +[0-9.]+ +[0-9.]+ +[0-9.]+")
crbm_workflow_test(predict_other_skeleton "" wf_model
  "-DARGS=predict ${WF}/m.crbm --data ${FIXTURES}/small.bvh --style small.bvh=brisk" -DEXPECT_RC=1
  "-DEXPECT=another skeleton")
# Held-out validation during training, early stopping, and the unfactored autoregressive term
# started at the least-squares fit (the file it writes loads and predicts).
crbm_workflow_test(train_validate wf_validated wf_data
  "-DARGS=train --model fcrbm --data ${WF}/data ${SMALL_FCRBM} --linear-ar --ar-init least-squares --past-noise 0 --epochs 6 --decay-epochs 2 --chain-start previous-frame --validate ${WF}/data --validate-every 2 --early-stop -o ${WF}/es.crbm"
  -DEXPECT_RC=0 "-DEXPECT=validation: [0-9]+ held-out frames.*validation epoch 2: [0-9.]+ .*validation epoch 6: .*validation: best [0-9.]+ at epoch [246]; the model keeps that epoch's parameters")
crbm_workflow_test(predict_validated "" wf_validated
  "-DARGS=predict ${WF}/es.crbm --data ${WF}/data --chains 1" -DEXPECT_RC=0 "-DEXPECT=fcrbm, one mean-field step +[0-9.]+")
crbm_workflow_test(early_stop_without_validation "" wf_data
  "-DARGS=train --model fcrbm --data ${WF}/data ${SMALL_FCRBM} --epochs 2 --early-stop -o ${WF}/never.crbm" -DEXPECT_RC=1
  "-DEXPECT=need held-out data: give --validate" -DNO_FILE=${WF}/never.crbm)
crbm_workflow_test(linear_ar_for_crbm "" wf_data
  "-DARGS=train --model crbm --data ${WF}/data --epochs 2 --linear-ar -o ${WF}/never.crbm" -DEXPECT_RC=1
  "-DEXPECT=--linear-ar is for fcrbm" -DNO_FILE=${WF}/never.crbm)
crbm_workflow_test(ar_init_without_term "" wf_data
  "-DARGS=train --model fcrbm --data ${WF}/data ${SMALL_FCRBM} --epochs 2 --ar-init least-squares -o ${WF}/never.crbm" -DEXPECT_RC=1
  "-DEXPECT=without an unfactored autoregressive term.*--linear-ar" -DNO_FILE=${WF}/never.crbm)
crbm_workflow_test(decay_longer_than_training "" wf_data
  "-DARGS=train --model fcrbm --data ${WF}/data ${SMALL_FCRBM} --epochs 3 --decay-epochs 5 -o ${WF}/never.crbm" -DEXPECT_RC=1
  "-DEXPECT=rate decay epochs must be in \\[0, epochs = 3\\], got 5" -DNO_FILE=${WF}/never.crbm)
# Parameter averaging: the model written is the mean over the last epochs' steps, said on the
# way out and in the JSON; a window longer than the training is refused.
crbm_workflow_test(train_average "" wf_data
  "-DARGS=train --model fcrbm --data ${WF}/data ${SMALL_FCRBM} --epochs 4 --average-epochs 2 -o ${WF}/averaged.crbm"
  -DEXPECT_RC=0 "-DEXPECT=the model is the mean of the parameters over the last 2 epochs \\([1-9][0-9]* steps\\).*wrote .*averaged.crbm")
crbm_workflow_test(train_average_json "" wf_data
  "-DARGS=train --model fcrbm --data ${WF}/data ${SMALL_FCRBM} --epochs 3 --average-epochs 1 --json -o ${WF}/averaged_json.crbm"
  -DEXPECT_RC=0 "-DEXPECT=\"averaged_steps\": [1-9][0-9]*")
crbm_workflow_test(train_average_cdbn "" wf_data
  "-DARGS=train --model cdbn --data ${WF}/data --hidden 20 --hidden2 10 --order 2 --order2 2 --epochs 3 --average-epochs 1 -o ${WF}/averaged_dbn.crbm"
  -DEXPECT_RC=0 "-DEXPECT=the model is the mean of the parameters over the last 1 epochs \\([1-9][0-9]* steps\\).*wrote .*averaged_dbn.crbm")
crbm_workflow_test(train_root_past_noise "" wf_data
  "-DARGS=train --model fcrbm --data ${WF}/data ${SMALL_FCRBM} --epochs 2 --past-noise 0.3 --root-past-noise 1 -o ${WF}/root_noise.crbm"
  -DEXPECT_RC=0 "-DEXPECT=past noise: 1 on the body root's features \\(velocity, height, turn, tilt\\), 0.3 on the others.*wrote .*root_noise.crbm")
crbm_workflow_test(train_root_past_noise_negative "" wf_data
  "-DARGS=train --model fcrbm --data ${WF}/data ${SMALL_FCRBM} --epochs 2 --root-past-noise -1 -o ${WF}/never_root.crbm"
  -DEXPECT_RC=1 "-DEXPECT=the root's past noise must be finite and >= 0, got -1" -DNO_FILE=${WF}/never_root.crbm)
crbm_workflow_test(train_root_past_noise_cdbn "" wf_data
  "-DARGS=train --model cdbn --data ${WF}/data --hidden 20 --hidden2 10 --order 2 --order2 2 --epochs 1 --root-past-noise 1 -o ${WF}/root_dbn.crbm"
  -DEXPECT_RC=0 "-DEXPECT=past noise: 1 on the body root's features.*wrote .*root_dbn.crbm")
# The level noise on the root's height and tilt: said on the way in, a cdbn's first layer takes it
# too, a negative one and feature files are refused.
crbm_workflow_test(train_root_level_noise "" wf_data
  "-DARGS=train --model fcrbm --data ${WF}/data ${SMALL_FCRBM} --epochs 2 --root-level-noise 0.3 -o ${WF}/level.crbm"
  -DEXPECT_RC=0 "-DEXPECT=level noise: 0.3 on the body root's height and tilt, one draw per training row for all its past frames.*wrote .*level.crbm")
crbm_workflow_test(train_root_level_noise_cdbn "" wf_data
  "-DARGS=train --model cdbn --data ${WF}/data --hidden 20 --hidden2 10 --order 2 --order2 2 --epochs 1 --root-level-noise 0.3 -o ${WF}/level_dbn.crbm"
  -DEXPECT_RC=0 "-DEXPECT=level noise: 0.3 on the body root's height and tilt.*wrote .*level_dbn.crbm")
crbm_workflow_test(train_root_level_noise_negative "" wf_data
  "-DARGS=train --model fcrbm --data ${WF}/data ${SMALL_FCRBM} --epochs 2 --root-level-noise -0.5 -o ${WF}/never_level.crbm"
  -DEXPECT_RC=1 "-DEXPECT=the root's level noise must be finite and >= 0, got -0.5" -DNO_FILE=${WF}/never_level.crbm)
# Rollout levels: said on the way in and in the model's info; a cdbn and feature files are refused.
crbm_workflow_test(train_rollout_levels "" wf_data
  "-DARGS=train --model fcrbm --data ${WF}/data ${SMALL_FCRBM} --epochs 5 --rollout-levels 6 -o ${WF}/rollout.crbm"
  -DEXPECT_RC=0 "-DEXPECT=rollout levels: every 1 epochs from epoch 2, 0.2 of the rows as rollouts of 6 frames.*wrote .*rollout.crbm")
# Fewer rollouts, refreshed less often; both need --rollout-levels and a fraction in (0, 1].
crbm_workflow_test(train_rollout_fraction "" wf_data
  "-DARGS=train --model fcrbm --data ${WF}/data ${SMALL_FCRBM} --epochs 5 --rollout-levels 6 --rollout-fraction 0.1 --rollout-every 2 -o ${WF}/rollout_sparse.crbm"
  -DEXPECT_RC=0 "-DEXPECT=rollout levels: every 2 epochs from epoch 2, 0.1 of the rows as rollouts of 6 frames.*wrote .*rollout_sparse.crbm")
crbm_workflow_test(train_rollout_fraction_alone "" wf_data
  "-DARGS=train --model fcrbm --data ${WF}/data ${SMALL_FCRBM} --epochs 2 --rollout-fraction 0.1 -o ${WF}/never_fraction.crbm"
  -DEXPECT_RC=nonzero "-DEXPECT=--rollout-fraction requires --rollout-levels" -DNO_FILE=${WF}/never_fraction.crbm)
crbm_workflow_test(train_rollout_fraction_range "" wf_data
  "-DARGS=train --model fcrbm --data ${WF}/data ${SMALL_FCRBM} --epochs 2 --rollout-levels 6 --rollout-fraction 1.5 -o ${WF}/never_fraction.crbm"
  -DEXPECT_RC=nonzero "-DEXPECT=--rollout-fraction: Value 1.5 not in range" -DNO_FILE=${WF}/never_fraction.crbm)
crbm_workflow_test(train_rollout_fraction_zero "" wf_data
  "-DARGS=train --model fcrbm --data ${WF}/data ${SMALL_FCRBM} --epochs 2 --rollout-levels 6 --rollout-fraction 0 -o ${WF}/never_fraction.crbm"
  -DEXPECT_RC=1 "-DEXPECT=rollout levels: the fraction must be positive" -DNO_FILE=${WF}/never_fraction.crbm)
crbm_workflow_test(train_rollout_levels_cdbn "" wf_data
  "-DARGS=train --model cdbn --data ${WF}/data --hidden 20 --hidden2 10 --order 2 --order2 2 --epochs 1 --rollout-levels 6 -o ${WF}/never_rollout_dbn.crbm"
  -DEXPECT_RC=1 "-DEXPECT=rollout levels are not supported for cdbn" -DNO_FILE=${WF}/never_rollout_dbn.crbm)
# The repeats after a divergence (tests/diverge_test.sh runs them): a count out of range is refused.
crbm_workflow_test(train_divergence_retries_negative "" wf_data
  "-DARGS=train --model fcrbm --data ${WF}/data ${SMALL_FCRBM} --epochs 2 --divergence-retries -1 -o ${WF}/never_retries.crbm"
  -DEXPECT_RC=105 "-DEXPECT=--divergence-retries: Value -1 not in range 0 to 30" -DNO_FILE=${WF}/never_retries.crbm)
crbm_workflow_test(train_halved_rate_epochs_negative "" wf_data
  "-DARGS=train --model fcrbm --data ${WF}/data ${SMALL_FCRBM} --epochs 2 --halved-rate-epochs -1 -o ${WF}/never_halved.crbm"
  -DEXPECT_RC=105 "-DEXPECT=--halved-rate-epochs: Value -1 must be 0 or more" -DNO_FILE=${WF}/never_halved.crbm)
# Numeric options say what the value must be (not a range up to the largest double).
crbm_workflow_test(train_epochs_zero "" wf_data
  "-DARGS=train --model fcrbm --data ${WF}/data ${SMALL_FCRBM} --epochs 0 -o ${WF}/never_epochs.crbm"
  -DEXPECT_RC=105 "-DEXPECT=--epochs: Value 0 must be more than 0" -DNO_FILE=${WF}/never_epochs.crbm)
# Blends of two styles' takes: said on the way in and kept in the model's info; feature files
# and models without labels are refused.
crbm_workflow_test(train_blend_takes wf_blend wf_data
  "-DARGS=train --model fcrbm --data ${WF}/data ${SMALL_FCRBM} --epochs 2 --blend-takes --checkpoint-every 1 -o ${WF}/blended.crbm"
  -DEXPECT_RC=0 "-DEXPECT=blended takes: 10 sequences, [0-9]+ frames, each a pair of styles' takes phase-aligned and averaged, labelled halfway.*wrote .*blended.crbm")
# A resumed run trains on the rows it ran on: with the blends when it had them, without when not.
crbm_workflow_test(resume_blend_takes "" wf_blend
  "-DARGS=train --model fcrbm --data ${WF}/data ${SMALL_FCRBM} --epochs 3 --blend-takes --resume ${WF}/blended.crbm.ckpt -o ${WF}/blended3.crbm"
  -DEXPECT_RC=0 "-DEXPECT=epoch 3/3.*wrote .*blended3.crbm \\(fcrbm, 3 epochs")
crbm_workflow_test(resume_blend_takes_dropped "" wf_blend
  "-DARGS=train --model fcrbm --data ${WF}/data ${SMALL_FCRBM} --epochs 3 --resume ${WF}/blended.crbm.ckpt -o ${WF}/never_unblended.crbm"
  -DEXPECT_RC=1 "-DEXPECT=blended.crbm.ckpt was trained with blended takes \\(10 sequences, [0-9]+ frames\\): resume with blended takes too"
  -DNO_FILE=${WF}/never_unblended.crbm)
crbm_workflow_test(resume_blend_takes_added "" wf_model
  "-DARGS=train --model fcrbm --data ${WF}/data ${SMALL_FCRBM} --epochs 6 --blend-takes --resume ${WF}/m.crbm.ckpt -o ${WF}/never_reblended.crbm"
  -DEXPECT_RC=1 "-DEXPECT=m.crbm.ckpt was trained without blended takes: resume without them"
  -DNO_FILE=${WF}/never_reblended.crbm)
crbm_cli_test(cpu.workflow.train_blend_takes_kept "cpu;cli;workflow" -DPROGRAM=grep
  "-DARGS=-a -o -E crbm.info.blend_takes.:.[0-9]+.sequences,.[0-9]+.frames ${WF}/blended.crbm"
  -DEXPECT_RC=0 "-DEXPECT=crbm.info.blend_takes.:.10 sequences, [0-9]+ frames")
set_tests_properties(cpu.workflow.train_blend_takes_kept PROPERTIES FIXTURES_REQUIRED wf_blend)
crbm_workflow_test(train_blend_takes_crbm "" wf_data
  "-DARGS=train --model crbm --data ${WF}/data --hidden 20 --order 3 --epochs 2 --blend-takes -o ${WF}/never_blended.crbm"
  -DEXPECT_RC=1 "-DEXPECT=blended takes need a model with style labels \\(fcrbm, style-crbm, gated-crbm\\), not crbm" -DNO_FILE=${WF}/never_blended.crbm)
crbm_workflow_test(train_root_children_heading "" wf_data
  "-DARGS=train --model fcrbm --data ${WF}/data ${SMALL_FCRBM} --epochs 2 --root-children heading -o ${WF}/heading.crbm"
  -DEXPECT_RC=0 "-DEXPECT=wrote .*heading.crbm")
crbm_workflow_test(train_root_children_bad "" wf_data
  "-DARGS=train --model fcrbm --data ${WF}/data ${SMALL_FCRBM} --epochs 2 --root-children sideways -o ${WF}/never_sideways.crbm"
  -DEXPECT_RC=nonzero "-DEXPECT=--root-children: sideways not in \\{local,heading\\}" -DNO_FILE=${WF}/never_sideways.crbm)
crbm_workflow_test(train_feature_scale_kinematic wf_kinematic wf_data
  "-DARGS=train --model fcrbm --data ${WF}/data ${SMALL_FCRBM} --epochs 2 --feature-scale kinematic -o ${WF}/kinematic.crbm"
  -DEXPECT_RC=0 "-DEXPECT=wrote .*kinematic.crbm")
crbm_workflow_test(generate_feature_scale_kinematic "" wf_kinematic
  "-DARGS=generate ${WF}/kinematic.crbm --frames 40 --style brisk -o ${WF}/kinematic_brisk.bvh"
  -DEXPECT_RC=0 "-DEXPECT=wrote .*kinematic_brisk.bvh")
crbm_workflow_test(train_feature_scale_bad "" wf_data
  "-DARGS=train --model fcrbm --data ${WF}/data ${SMALL_FCRBM} --epochs 2 --feature-scale joint -o ${WF}/never_joint.crbm"
  -DEXPECT_RC=nonzero "-DEXPECT=--feature-scale: joint not in \\{unit,kinematic\\}" -DNO_FILE=${WF}/never_joint.crbm)
crbm_workflow_test(train_root_velocity_foot wf_foot wf_data
  "-DARGS=train --model fcrbm --data ${WF}/data ${SMALL_FCRBM} --epochs 2 --root-velocity foot -o ${WF}/foot.crbm"
  -DEXPECT_RC=0 "-DEXPECT=wrote .*foot.crbm")
crbm_workflow_test(generate_root_velocity_foot "" wf_foot
  "-DARGS=generate ${WF}/foot.crbm --frames 40 --style brisk -o ${WF}/foot_brisk.bvh"
  -DEXPECT_RC=0 "-DEXPECT=wrote .*foot_brisk.bvh")
crbm_workflow_test(train_root_velocity_bad "" wf_data
  "-DARGS=train --model fcrbm --data ${WF}/data ${SMALL_FCRBM} --epochs 2 --root-velocity hand -o ${WF}/never_hand.crbm"
  -DEXPECT_RC=nonzero "-DEXPECT=--root-velocity: hand not in \\{root,foot\\}" -DNO_FILE=${WF}/never_hand.crbm)
crbm_workflow_test(train_smooth_data "" wf_data
  "-DARGS=train --model fcrbm --data ${WF}/data ${SMALL_FCRBM} --epochs 2 --smooth-data 0.033 -o ${WF}/smoothed.crbm"
  -DEXPECT_RC=0 "-DEXPECT=wrote .*smoothed.crbm")
crbm_workflow_test(train_smooth_data_negative "" wf_data
  "-DARGS=train --model fcrbm --data ${WF}/data ${SMALL_FCRBM} --epochs 2 --smooth-data -0.5 -o ${WF}/never_smoothed.crbm"
  -DEXPECT_RC=1 "-DEXPECT=the smoothing's sigma must be finite and >= 0 seconds, got -0.5" -DNO_FILE=${WF}/never_smoothed.crbm)
crbm_cli_test(cpu.cli.train_smooth_data_features "cpu;cli"
  "-DARGS=train --model crbm --data ${FIXTURES}/cells.mat --epochs 1 --smooth-data 0.033 -o ${CMAKE_CURRENT_BINARY_DIR}/never_smooth_mat.crbm"
  -DEXPECT_RC=1 "-DEXPECT=smoothing is for BVH motion, not feature files"
  -DNO_FILE=${CMAKE_CURRENT_BINARY_DIR}/never_smooth_mat.crbm)
crbm_cli_test(cpu.cli.train_feature_scale_features "cpu;cli"
  "-DARGS=train --model crbm --data ${FIXTURES}/cells.mat --epochs 1 --feature-scale kinematic -o ${CMAKE_CURRENT_BINARY_DIR}/never_kinematic_mat.crbm"
  -DEXPECT_RC=1 "-DEXPECT=the feature scale 'kinematic' is for BVH motion, not feature files"
  -DNO_FILE=${CMAKE_CURRENT_BINARY_DIR}/never_kinematic_mat.crbm)
crbm_cli_test(cpu.cli.train_root_children_features "cpu;cli"
  "-DARGS=train --model crbm --data ${FIXTURES}/cells.mat --epochs 1 --root-children heading -o ${CMAKE_CURRENT_BINARY_DIR}/never_heading_mat.crbm"
  -DEXPECT_RC=1 "-DEXPECT=the heading frame for the body root's children is for BVH motion, not feature files"
  -DNO_FILE=${CMAKE_CURRENT_BINARY_DIR}/never_heading_mat.crbm)
crbm_cli_test(cpu.cli.train_root_velocity_features "cpu;cli"
  "-DARGS=train --model crbm --data ${FIXTURES}/cells.mat --epochs 1 --root-velocity foot -o ${CMAKE_CURRENT_BINARY_DIR}/never_foot_mat.crbm"
  -DEXPECT_RC=1 "-DEXPECT=the root velocity 'foot' is for BVH motion, not feature files"
  -DNO_FILE=${CMAKE_CURRENT_BINARY_DIR}/never_foot_mat.crbm)
crbm_cli_test(cpu.cli.train_blend_takes_features "cpu;cli"
  "-DARGS=train --model crbm --data ${FIXTURES}/cells.mat --epochs 1 --blend-takes -o ${CMAKE_CURRENT_BINARY_DIR}/never_blended_mat.crbm"
  -DEXPECT_RC=1 "-DEXPECT=blended takes need BVH takes, not feature files"
  -DNO_FILE=${CMAKE_CURRENT_BINARY_DIR}/never_blended_mat.crbm)
crbm_cli_test(cpu.cli.train_root_past_noise_features "cpu;cli"
  "-DARGS=train --model crbm --data ${FIXTURES}/cells.mat --epochs 1 --root-past-noise 1 -o ${CMAKE_CURRENT_BINARY_DIR}/never_root_mat.crbm"
  -DEXPECT_RC=1 "-DEXPECT=the root's past noise needs BVH motion \\(a body root\\), not feature files"
  -DNO_FILE=${CMAKE_CURRENT_BINARY_DIR}/never_root_mat.crbm)
crbm_cli_test(cpu.cli.train_root_level_noise_features "cpu;cli"
  "-DARGS=train --model crbm --data ${FIXTURES}/cells.mat --epochs 1 --root-level-noise 0.3 -o ${CMAKE_CURRENT_BINARY_DIR}/never_level_mat.crbm"
  -DEXPECT_RC=1 "-DEXPECT=the root's level noise needs BVH motion \\(a body root\\), not feature files"
  -DNO_FILE=${CMAKE_CURRENT_BINARY_DIR}/never_level_mat.crbm)
crbm_cli_test(cpu.cli.train_rollout_levels_features "cpu;cli"
  "-DARGS=train --model crbm --data ${FIXTURES}/cells.mat --epochs 1 --rollout-levels 6 -o ${CMAKE_CURRENT_BINARY_DIR}/never_rollout_mat.crbm"
  -DEXPECT_RC=1 "-DEXPECT=rollout levels need BVH motion \\(a body root\\), not feature files"
  -DNO_FILE=${CMAKE_CURRENT_BINARY_DIR}/never_rollout_mat.crbm)
crbm_workflow_test(average_longer_than_training "" wf_data
  "-DARGS=train --model fcrbm --data ${WF}/data ${SMALL_FCRBM} --epochs 3 --average-epochs 5 -o ${WF}/never.crbm" -DEXPECT_RC=1
  "-DEXPECT=average epochs must be in \\[0, epochs = 3\\], got 5" -DNO_FILE=${WF}/never.crbm)
crbm_workflow_test(fcrbm_without_labels "" wf_data
  "-DARGS=train --model fcrbm --data ${FIXTURES}/small.bvh --epochs 1 -o ${WF}/never.crbm" -DEXPECT_RC=1
  "-DEXPECT=needs style labels" -DNO_FILE=${WF}/never.crbm)
crbm_workflow_test(bad_model_option "" ""
  "-DARGS=train --model rbm3 --data ${FIXTURES}/small.bvh -o ${WF}/never.crbm" -DEXPECT_RC=nonzero
  "-DEXPECT=crbm, fcrbm, cdbn|crbm,fcrbm,cdbn|not in")
crbm_workflow_test(train_cdbn "" wf_data
  "-DARGS=train --model cdbn --data ${WF}/data --hidden 20 --hidden2 10 --order 2 --order2 2 --epochs 3 -o ${WF}/dbn.crbm"
  -DEXPECT_RC=0 "-DEXPECT=layer 2 epoch")
set_tests_properties(cpu.workflow.train_cdbn PROPERTIES FIXTURES_SETUP wf_dbn)
crbm_workflow_test(generate_cdbn "" wf_dbn
  "-DARGS=generate ${WF}/dbn.crbm --frames 30 -o ${WF}/dbn.bvh" -DEXPECT_RC=0)
crbm_workflow_test(mit_train "" ""
  "-DARGS=train --model crbm --data ${CRBM_TEST_DATA}/mit-normal-walk/mit_mocap.mat --epochs 300 -o ${WF}/mit.crbm --quiet"
  -DEXPECT_RC=0 -DNEEDS_FILE=${CRBM_TEST_DATA}/mit-normal-walk/mit_mocap.mat)
set_tests_properties(cpu.workflow.mit_train PROPERTIES FIXTURES_SETUP wf_mit LABELS "cpu;cli;workflow;data")
crbm_workflow_test(mit_predict "" wf_mit
  "-DARGS=predict ${WF}/mit.crbm --data ${CRBM_TEST_DATA}/mit-normal-walk/mit_mocap.mat --variable test_data --chains 2 --ar-data ${CRBM_TEST_DATA}/mit-normal-walk/mit_mocap.mat"
  -DEXPECT_RC=0 "-DEXPECT=previous frame +4.90.*fitted on --ar-data +2.58" -DNEEDS_FILE=${CRBM_TEST_DATA}/mit-normal-walk/mit_mocap.mat)
# A data test too: without the label, excluding `data` (the ASan run) would still pull in the
# training it needs as its fixture.
set_tests_properties(cpu.workflow.mit_predict PROPERTIES LABELS "cpu;cli;workflow;data")
crbm_workflow_test(demo wf_demo ""
  "-DARGS=demo -o ${WF}/demo --epochs 10 --quiet" -DEXPECT_RC=0 "-DEXPECT=viewer.html")

# crbm compare at small sizes: every model type gets a row (the style-aware ones with their
# generation figures), on both backends; unlabelled data is refused.
set(SMALL_COMPARE "--hidden 20 --order 3 --factors 10 --style-features 5 --cd 2 --epochs 2 --frames 40 --quiet")
crbm_cli_test_each_backend(workflow.compare "cli;workflow"
  "-DARGS=compare --backend @BACKEND@ --data ${WF}/data ${SMALL_COMPARE} --json"
  -DEXPECT_RC=0 "-DEXPECT=\"test_takes\": 5.*\"model\": \"previous frame\".*\"model\": \"AR\\(3\\) least squares\".*\"model\": \"crbm\", \"parameters\": [1-9][0-9]*.*\"model\": \"style-crbm\".*\"styles_recognised\": [0-5], \"speed_error\": [0-9.e+-]+, \"transition_jump\": [0-9.e+-]+.*\"model\": \"gated-crbm\".*\"model\": \"factored-crbm\".*\"model\": \"fcrbm\".*\"transition_jump\"")
foreach(backend IN LISTS CRBM_TEST_BACKENDS)
  set_tests_properties(${backend}.workflow.compare PROPERTIES FIXTURES_REQUIRED wf_data)
endforeach()
crbm_workflow_test(compare_table "" wf_data
  "-DARGS=compare --data ${WF}/data ${SMALL_COMPARE} --models crbm,fcrbm"
  -DEXPECT_RC=0 "-DEXPECT=\\| previous frame \\| - \\| - \\| [0-9.]+ \\|.*\\| fcrbm \\| [0-9]+ \\| [0-9.]+ s \\| [0-9.]+ \\| [0-9.]+ \\| [0-5]/5 \\|.*per held-out style")
# The recipe's feature scale for the models compared, and for the demo's own gaits.
crbm_workflow_test(compare_feature_scale "" wf_data
  "-DARGS=compare --data ${WF}/data ${SMALL_COMPARE} --models crbm --feature-scale kinematic"
  -DEXPECT_RC=0 "-DEXPECT=CD-2, kinematic feature scale, ground velocity of the root, seed 1.*\\| crbm \\|")
crbm_workflow_test(compare_root_velocity "" wf_data
  "-DARGS=compare --data ${WF}/data ${SMALL_COMPARE} --models crbm --root-velocity foot --json"
  -DEXPECT_RC=0 "-DEXPECT=\"root_velocity\": \"foot\".*\"model\": \"crbm\"")
# The generation recipe's parameter averaging for the models compared: said in the table's
# header and the JSON; a window longer than the training is refused.
crbm_workflow_test(compare_average_epochs "" wf_data
  "-DARGS=compare --data ${WF}/data ${SMALL_COMPARE} --models crbm --average-epochs 1"
  -DEXPECT_RC=0 "-DEXPECT=2 epochs \\(parameters averaged over the last 1\\), H 20.*\\| crbm \\|")
crbm_workflow_test(compare_average_epochs_json "" wf_data
  "-DARGS=compare --data ${WF}/data ${SMALL_COMPARE} --models fcrbm --average-epochs 2 --json"
  -DEXPECT_RC=0 "-DEXPECT=\"epochs\": 2, \"average_epochs\": 2,.*\"model\": \"fcrbm\"")
crbm_workflow_test(compare_average_epochs_too_many "" wf_data
  "-DARGS=compare --data ${WF}/data ${SMALL_COMPARE} --models crbm --average-epochs 3"
  -DEXPECT_RC=1 "-DEXPECT=average epochs must be in \\[0, epochs = 2\\], got 3")
crbm_workflow_test(demo_feature_scale "" ""
  "-DARGS=demo -o ${WF}/demo_kinematic --epochs 2 --frames 30 --feature-scale kinematic --json"
  -DEXPECT_RC=0 "-DEXPECT=\"feature_scale\": \"kinematic\"")
crbm_workflow_test(demo_root_velocity "" ""
  "-DARGS=demo -o ${WF}/demo_foot --epochs 2 --frames 30 --root-velocity foot"
  -DEXPECT_RC=0 "-DEXPECT=unit feature scale, ground velocity of the foot.*viewer.html")
# The demo's training noise, parameter averaging and seed: said in the JSON and kept in the
# model file (a later step reads them there); a window longer than the training, or a negative
# noise, is refused before any training, and no folder is made.
crbm_workflow_test(demo_training_noise wf_demo_noise ""
  "-DARGS=demo -o ${WF}/demo_noise --epochs 3 --frames 30 --past-noise 0.45 --average-epochs 2 --seed 3 --json"
  -DEXPECT_RC=0 "-DEXPECT=\"past_noise\": 0.45, \"average_epochs\": 2, \"seed\": 3, \"bvh\"")
crbm_cli_test(cpu.workflow.demo_training_noise_kept "cpu;cli;workflow" -DPROGRAM=grep
  "-DARGS=-a -o -E crbm.hyper.seed.:.[0-9]+|crbm.info.average[a-z_]+.:.[0-9]+|crbm.info.past_noise.:.[0-9.]+ ${WF}/demo_noise/demo.crbm"
  -DEXPECT_RC=0 "-DEXPECT=crbm.hyper.seed.:.3.*crbm.info.average_epochs.:.2.*crbm.info.averaged_steps.:.[1-9][0-9]*.*crbm.info.past_noise.:.0.45")
set_tests_properties(cpu.workflow.demo_training_noise_kept PROPERTIES FIXTURES_REQUIRED wf_demo_noise)
crbm_workflow_test(demo_average_epochs_too_many "" ""
  "-DARGS=demo -o ${WF}/demo_never_avg --epochs 2 --average-epochs 3"
  -DEXPECT_RC=1 "-DEXPECT=average epochs must be in \\[0, epochs = 2\\], got 3" -DNO_FILE=${WF}/demo_never_avg)
crbm_workflow_test(demo_past_noise_bad "" ""
  "-DARGS=demo -o ${WF}/demo_never_noise --epochs 2 --past-noise -0.5"
  -DEXPECT_RC=1 "-DEXPECT=past noise must be finite and >= 0" -DNO_FILE=${WF}/demo_never_noise)
crbm_workflow_test(demo_feature_scale_bad "" ""
  "-DARGS=demo -o ${WF}/demo_never --epochs 2 --feature-scale metric"
  -DEXPECT_RC=105 "-DEXPECT=--feature-scale: metric not in {unit,kinematic}")
crbm_workflow_test(compare_unlabelled "" ""
  "-DARGS=compare --data ${FIXTURES}/small.bvh --epochs 1" -DEXPECT_RC=1 "-DEXPECT=needs BVH takes labelled")
crbm_workflow_test(compare_bad_model "" ""
  "-DARGS=compare --data ${FIXTURES}/small.bvh --models crbm,rbm3" -DEXPECT_RC=nonzero "-DEXPECT=rbm3")

# crbm evaluate and crbm view on clips generated on each backend from the workflow's model.
foreach(backend IN LISTS CRBM_TEST_BACKENDS)
  add_test(NAME ${backend}.workflow.evaluate COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/evaluate_test.sh
    $<TARGET_FILE:crbm_cli> ${WF}/m.crbm ${WF}/data ${WF}/evaluate-${backend} ${backend})
  set_tests_properties(${backend}.workflow.evaluate PROPERTIES FIXTURES_REQUIRED "wf_model;wf_data"
    LABELS "${backend};cli;workflow" SKIP_REGULAR_EXPRESSION "CRBM_SKIP:" ENVIRONMENT "${CRBM_TEST_ENV}")
endforeach()

# bench/pick_by_motion.sh (the checkpoint choice of docs/quality.md) on the workflow's model.
add_test(NAME cpu.workflow.pick_by_motion COMMAND bash ${PROJECT_SOURCE_DIR}/bench/pick_by_motion.sh --frames 60
  --reference ${WF}/data ${WF}/m.crbm ${WF}/m.crbm)
set_tests_properties(cpu.workflow.pick_by_motion PROPERTIES FIXTURES_REQUIRED "wf_model;wf_data" LABELS "cpu;cli;workflow"
  ENVIRONMENT "CRBM=$<TARGET_FILE:crbm_cli>;CRBM_BACKEND=cpu"
  PASS_REGULAR_EXPRESSION "m.crbm: \\(speed within 10%, skate at most 1.3x, recognised\\): [0-5] of 5 styles meet them.*best: .*m.crbm")

# bench/generation_checks.sh (blends, transitions and a long run; docs/quality.md) on the same model;
# the pair's styles are generated alone too: the per-style table holds those two (and no third),
# and the blend's line says where it lies between them.
add_test(NAME cpu.workflow.generation_checks COMMAND bash ${PROJECT_SOURCE_DIR}/bench/generation_checks.sh
  --frames 60 --long 150 --pairs normal+brisk --reference ${WF}/data ${WF}/m.crbm)
set_tests_properties(cpu.workflow.generation_checks PROPERTIES FIXTURES_REQUIRED "wf_model;wf_data"
  LABELS "cpu;cli;workflow" ENVIRONMENT "CRBM=$<TARGET_FILE:crbm_cli>;CRBM_BACKEND=cpu"
  FAIL_REGULAR_EXPRESSION "\\| tired \\| "
  PASS_REGULAR_EXPRESSION "a 150-frame run through .*\\| brisk \\| 1 \\| .*\\| normal \\| 1 \\| .*blend blend_normal_brisk.bvh \\(normal \\+ brisk\\): speed at -?[0-9.]+, pose at -?[0-9.]+ of the way from normal to brisk: (not )?between[;] from the generated normal to brisk: speed at -?[0-9.]+, pose at -?[0-9.]+.*transition long_run.bvh \\([a-z]+ -> [a-z]+\\): largest step [0-9.]+x.*transition transition_normal_brisk.bvh \\(normal -> brisk\\): largest step [0-9.]+x.*every target: (met \\(2 of 2 styles, 1 of 1 blends between, 2 of 2 transitions smooth without a freeze\\)|missed \\([0-2] of 2 styles, [01] of 1 blends between, [0-2] of 2 transitions smooth without a freeze\\)[;] missed: [a-z_.]+)")

# bench/train_until_met.sh: training seeds tried until one meets every target on the reference;
# the kept model is that seed's, nothing is written when none does (tests/train_until_met_test.sh).
add_test(NAME cpu.workflow.train_until_met COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/train_until_met_test.sh
  $<TARGET_FILE:crbm_cli> ${CMAKE_CURRENT_BINARY_DIR}/train_until_met_test)
set_tests_properties(cpu.workflow.train_until_met PROPERTIES LABELS "cpu;cli;workflow")

# bench/blend_curve.sh: blends at each weight against the takes and the model's own two styles; a
# missing style argument is a usage error.
add_test(NAME cpu.workflow.blend_curve COMMAND bash ${PROJECT_SOURCE_DIR}/bench/blend_curve.sh
  --frames 60 --steps 4 --reference ${WF}/data ${WF}/m.crbm normal brisk)
set_tests_properties(cpu.workflow.blend_curve PROPERTIES FIXTURES_REQUIRED "wf_model;wf_data"
  LABELS "cpu;cli;workflow" ENVIRONMENT "CRBM=$<TARGET_FILE:crbm_cli>;CRBM_BACKEND=cpu"
  PASS_REGULAR_EXPRESSION "normal to brisk, generation seed 1, 60 frames per clip.*\\| 0.250 \\| -?[0-9.]+ \\| -?[0-9.]+ \\| -?[0-9.]+ \\| -?[0-9.]+ \\| (not )?between \\|.*\\| 0.500 \\| .*\\| 0.750 \\| -?[0-9.]+ \\| -?[0-9.]+ \\| -?[0-9.]+ \\| -?[0-9.]+ \\| (not )?between \\|")
crbm_cli_test(cpu.cli.blend_curve_usage "cpu;cli" -DPROGRAM=bash
  "-DARGS=${PROJECT_SOURCE_DIR}/bench/blend_curve.sh --reference ${WF}/data ${WF}/m.crbm normal"
  -DEXPECT_RC=2 "-DEXPECT=^usage: .*blend_curve.sh .*MODEL A B")

# bench_foot_contacts (docs/quality.md) on two of the workflow's takes: the bands, then a line per
# foot joint (it exits 1 when the joints' parts do not add up to the clip's skate).
if(TARGET bench_foot_contacts)
  add_test(NAME cpu.workflow.foot_contacts COMMAND $<TARGET_FILE:bench_foot_contacts>
    ${WF}/data/synthetic_brisk_1.bvh ${WF}/data/synthetic_stiff_2.bvh)
  set_tests_properties(cpu.workflow.foot_contacts PROPERTIES FIXTURES_REQUIRED "wf_data"
    LABELS "cpu;workflow" FAIL_REGULAR_EXPRESSION "bench_foot_contacts: "
    PASS_REGULAR_EXPRESSION "synthetic_brisk_1.bvh: skate [0-9.]+, 4 feet.*\n  RightFoot_End: part [0-9.]+, planted [0-9.]+ \\([0-9]+%\\), plants' lowest [0-9.]+ h0 \\(sd [0-9.]+\\)[;] with each step's own floor: part [0-9.]+, planted [0-9.]+ \\([0-9]+%\\), [0-9]+ contacts of [0-9.]+ frames, speed by quarter [0-9.]+ / [0-9.]+ / [0-9.]+ / [0-9.]+\n.*synthetic_stiff_2.bvh: skate [0-9.]+, 4 feet.*\n  RightFoot_End: part ")
endif()

# Motion quality on the shared takes at a short budget (20 epochs, ~35 s): speed and foot skate
# against the validation takes, and a 10,000-frame run that must not diverge or freeze. The
# limits (mean |speed error| 0.15, mean skate ratio 1.6) are about twice the worst of training
# seeds 1-3 at this budget (docs/quality.md); CI runs seed 1.
add_test(NAME cpu.quality.bandai2 COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/quality_test.sh
  $<TARGET_FILE:crbm_cli> ${CMAKE_CURRENT_BINARY_DIR}/quality 1 0.15 1.6)
set_tests_properties(cpu.quality.bandai2 PROPERTIES LABELS "cpu;cli;data" SKIP_REGULAR_EXPRESSION "CRBM_SKIP:"
  ENVIRONMENT "${CRBM_TEST_ENV}")

# The viewer renders in headless Chromium: a picture that is not blank, and frames that advance.
add_test(NAME cpu.viewer.chromium COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/viewer_test.sh
  ${WF}/demo/viewer.html ${CMAKE_CURRENT_BINARY_DIR}/viewer.png)
set_tests_properties(cpu.viewer.chromium PROPERTIES FIXTURES_REQUIRED wf_demo LABELS "cpu;viewer"
  SKIP_REGULAR_EXPRESSION "CRBM_SKIP:")

# Ctrl-C during training: exit 130, no model written, the last checkpoint intact and loadable.
add_test(NAME cpu.workflow.interrupt COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/interrupt_test.sh
  $<TARGET_FILE:crbm_cli> ${WF}/data ${WF}/interrupt)
set_tests_properties(cpu.workflow.interrupt PROPERTIES FIXTURES_REQUIRED wf_data LABELS "cpu;cli;workflow")

# The malformed-input corpus (BVH, model, label and MAT files, options, environment variables).
add_test(NAME cpu.malformed_inputs COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/malformed_inputs.sh
  $<TARGET_FILE:crbm_cli> ${CMAKE_CURRENT_SOURCE_DIR}/data ${CRBM_BUILD_OPENCL})
set_tests_properties(cpu.malformed_inputs PROPERTIES LABELS "cpu;cli;reliability")
# SIGKILL at random moments while training writes checkpoints and models: both always load.
add_test(NAME cpu.kill_while_writing COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/kill_test.sh
  $<TARGET_FILE:crbm_cli> ${CMAKE_CURRENT_BINARY_DIR}/kill_test 40)
set_tests_properties(cpu.kill_while_writing PROPERTIES LABELS "cpu;cli;reliability")
# Every output written past RLIMIT_FSIZE, into a full tmpfs, into a read-only folder and into a
# folder that vanishes mid-run, and a model file read while others replace it (fs_faults_test.sh).
add_test(NAME cpu.reliability.fs_faults COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/fs_faults_test.sh
  $<TARGET_FILE:crbm_cli>)
set_tests_properties(cpu.reliability.fs_faults PROPERTIES LABELS "cpu;cli;reliability")
# Training killed with SIGKILL 20 times and resumed from its checkpoint ends with the uninterrupted
# run's model, byte for byte (kill_resume_test.sh; fewer epochs on OpenCL, whose epochs are slower).
add_test(NAME cpu.reliability.kill_resume COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/kill_resume_test.sh
  $<TARGET_FILE:crbm_cli> cpu 20 600)
set_tests_properties(cpu.reliability.kill_resume PROPERTIES LABELS "cpu;cli;reliability;slow" ENVIRONMENT "${CRBM_TEST_ENV}")
if(CRBM_BUILD_OPENCL)
  add_test(NAME opencl.reliability.kill_resume COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/kill_resume_test.sh
    $<TARGET_FILE:crbm_cli> opencl 20 150)
  set_tests_properties(opencl.reliability.kill_resume PROPERTIES LABELS "opencl;cli;reliability;slow"
    ENVIRONMENT "${CRBM_TEST_ENV}" SKIP_REGULAR_EXPRESSION "CRBM_SKIP:")
  # OpenCL under load: on PoCL no product compiles CLBlast's kernels (from an empty PoCL cache), and
  # an OpenCL process runs no crbm worker threads (opencl_load_test.sh).
  set(load_example -)
  if(TARGET example_opencl_host)
    set(load_example $<TARGET_FILE:example_opencl_host>)
  endif()
  add_test(NAME opencl.reliability.under_load COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/opencl_load_test.sh
    $<TARGET_FILE:crbm_cli> ${load_example})
  set_tests_properties(opencl.reliability.under_load PROPERTIES LABELS "opencl;cli;reliability"
    ENVIRONMENT "${CRBM_TEST_ENV}" SKIP_REGULAR_EXPRESSION "CRBM_SKIP:")
endif()

if(CRBM_BUILD_OPENCL)
  # Out of device memory (PoCL's POCL_MEMORY_LIMIT, in GB; a buffer may take a quarter): a
  # DeviceError naming it, exit 1, no model, no crash. Once for a tensor too large, once for
  # CLBlast's scratch buffer (its own allocation would end the process: crbm makes it).
  crbm_cli_test(opencl.cli.out_of_device_memory "opencl;cli;reliability"
    "-DARGS=train --model crbm --data ${WF}/data --hidden 1000000 --epochs 1 --quiet -o ${WF}/oom.crbm"
    "-DENV=CRBM_BACKEND=opencl\;POCL_MEMORY_LIMIT=1" -DNEEDS_OPENCL=1 -DEXPECT_RC=1
    "-DEXPECT=out of device memory: a 320 MiB tensor" -DNO_FILE=${WF}/oom.crbm)
  crbm_cli_test(opencl.cli.out_of_device_memory_clblast "opencl;cli;reliability"
    "-DARGS=train --model crbm --data ${WF}/data --hidden 300000 --epochs 1 --quiet -o ${WF}/oom2.crbm"
    "-DENV=CRBM_BACKEND=opencl\;CRBM_OPENCL_GEMM=clblast\;POCL_MEMORY_LIMIT=1" -DNEEDS_OPENCL=1 -DEXPECT_RC=1
    "-DEXPECT=out of device memory: CLBlast needs" -DNO_FILE=${WF}/oom2.crbm)
  set_tests_properties(opencl.cli.out_of_device_memory opencl.cli.out_of_device_memory_clblast
    PROPERTIES FIXTURES_REQUIRED wf_data)
endif()

# A diverging training run: clear message, no model, the last checkpoint intact.
add_test(NAME cpu.diverge_keeps_checkpoint COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/diverge_test.sh
  $<TARGET_FILE:crbm_cli> ${CMAKE_CURRENT_BINARY_DIR}/diverge_test)
set_tests_properties(cpu.diverge_keeps_checkpoint PROPERTIES LABELS "cpu;cli;reliability")

# crbm bench at small shapes (the figures are printed, never asserted: this only keeps it working).
crbm_cli_test_each_backend(cli.bench_train cli
  "-DARGS=bench train --backend @BACKEND@ --hidden 50 --factors 20 --style-features 10 --order 3 --steps 2 --reps 1 --sgemm 64 --json"
  -DEXPECT_RC=0 "-DEXPECT=\"ratio\": [0-9.]+, \"openblas_gemm_only_ms\": [0-9.]+, \"ratio_to_fastest_gemms\": [0-9.]+.*\"downloads_per_step\": 0.5000.*\"allocations_per_step\": 0.0000.*\"sgemm_size\": 64, \"sgemm_gflops\": [0-9.]+, \"step_fraction_of_sgemm\": [0-9.]+")
# With halfway label blends (as blended takes train on), 28 label groups in each minibatch: forced
# collapsed, each group's G is mixed from the labels' own, with no allocation per step.
crbm_cli_test_each_backend(cli.bench_train_label_blends cli
  "-DARGS=bench train --backend @BACKEND@ --hidden 50 --factors 20 --style-features 10 --order 3 --steps 2 --reps 1 --sgemm 0 --label-blends 21 --chain collapsed --json"
  -DEXPECT_RC=0 "-DEXPECT=\"allocations_per_step\": 0.0000.*\"chain\": \"collapsed\".*\"label_blends\": 21, \"mixed_by_label\": true")
crbm_cli_test(cpu.cli.bench_train_label_blends_bad "cpu;cli"
  "-DARGS=bench train --backend cpu --hidden 50 --factors 20 --style-features 10 --order 3 --steps 2 --reps 1 --sgemm 0 --label-blends 22"
  -DEXPECT_RC=1 "-DEXPECT=--label-blends: at most L \\(L - 1\\) / 2 = 21 pairs of 7 labels, got 22")
crbm_cli_test_each_backend(cli.bench_generate cli
  "-DARGS=bench generate --backend @BACKEND@ --hidden 50 --factors 20 --style-features 10 --order 3 --streams 4 --frames 5 --gibbs 5 --reps 1 --json"
  -DEXPECT_RC=0 "-DEXPECT=\"downloads_per_frame\": 0.0000, \"allocations_per_frame\": 0.0000")

crbm_cli_test_each_backend(cli.bench_load cli
  "-DARGS=bench load --backends @BACKEND@ --hidden 50 --factors 20 --style-features 10 --order 3 --steps 2 --reps 1 --rounds 1 --loops 1 --json"
  -DEXPECT_RC=0 "-DEXPECT=\"loops\": 1, \"rounds\": 1, \"backends\": .{\"backend\": \"@BACKEND@\", .*\"quiet_ms\": [0-9.]+, \"loaded_ms\": [0-9.]+, \"ratio\": [0-9.]+")

crbm_cli_test_each_backend(cli.bench_scaling cli
  "-DARGS=bench scaling --backend @BACKEND@ --hidden 50 --factors 20 --style-features 10 --order 3 --cd 1 --reps 1 --batches 1,20 --hiddens 30 --orders 2 --json"
  -DEXPECT_RC=0 "-DEXPECT=\"device_mib\": [0-9.]+, \"peak_rss_mib\": [0-9.]+}, \"points\": .{\"vary\": \"batch\", \"value\": 1,.*\"vary\": \"batch\", \"value\": 20,.*\"vary\": \"hidden\", \"value\": 30,.*\"vary\": \"order\", \"value\": 2,")
