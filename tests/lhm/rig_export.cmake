# softdeca export-rig: the small template's linear rig as an inference-library identity file
# (.sdrig), read back by the library in the summary's byte count; a wrong extension is bad input.
softdeca_add_cli_test(NAME cli_export_rig ARGS export-rig ${_tmpl} --out ${_rig_out}/rig/template.sdrig
  SUMMARY ${_rig_out}/rig/summary.json SUMMARY_CHECKS "ok=true" "shapes=52" "identity=template" LABELS pipeline)
set_tests_properties(cli_export_rig PROPERTIES FIXTURES_REQUIRED rig_template)
rig_bad_input(cli_export_rig_extension ${_rig_out}/rig_bad/x.obj "x\\.obj: --out: expected a \\.sdrig file name"
  export-rig ${_tmpl} --out ${_rig_out}/rig_bad/x.obj)
set_tests_properties(cli_export_rig_extension PROPERTIES FIXTURES_REQUIRED rig_template)
