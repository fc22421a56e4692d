# The Python client (client/python) against a real eddyd, with pytest:
# one ctest per test module. Debian's python3 (/usr/bin/python3) for its
# grpcio, protobuf, numpy and pytest modules (scripts/setup.sh installs them).
set(eddy_python_modules
  Sessions test_sessions
  Fields test_fields
  SecurityAndPackaging test_security_and_packaging
  Metrics test_metrics)
while(eddy_python_modules)
  list(POP_FRONT eddy_python_modules name module)
  add_test(NAME PythonClient.${name}
           COMMAND /usr/bin/python3 -m pytest -q -p no:cacheprovider
                   ${PROJECT_SOURCE_DIR}/client/python/tests/${module}.py
                   --eddyd $<TARGET_FILE:eddyd>
           WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}/client/python/tests)
  set_tests_properties(PythonClient.${name} PROPERTIES TIMEOUT 300)
endwhile()
# The files eddy writes (.pvd/.vtp, .npz, .ply, .vti, .npy), read back with
# VTK (python3-vtk9) and NumPy; needs the eddy binary too.
add_test(NAME PythonClient.CliFiles
         COMMAND /usr/bin/python3 -m pytest -q -p no:cacheprovider
                 ${PROJECT_SOURCE_DIR}/client/python/tests/test_cli_files.py
                 --eddyd $<TARGET_FILE:eddyd> --eddy $<TARGET_FILE:eddy>
         WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}/client/python/tests)
set_tests_properties(PythonClient.CliFiles PROPERTIES TIMEOUT 300)
