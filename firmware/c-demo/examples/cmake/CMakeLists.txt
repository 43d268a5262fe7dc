cmake_minimum_required(VERSION 3.16)
project(ismc_nn_app C)

# --- the ISMC-NN library: built by cargo (scheduled for the Cortex-M4), imported as a static
# library with its header ---
set(ISMC_NN_ROOT "${CMAKE_CURRENT_LIST_DIR}/../../../.." CACHE PATH "the ismc-usm repository")
set(ISMC_NN_TARGET_DIR "${ISMC_NN_ROOT}/target" CACHE PATH "cargo's target directory")
set(ISMC_NN_TRIPLE thumbv7em-none-eabihf)
set(ISMC_NN_LIB "${ISMC_NN_TARGET_DIR}/${ISMC_NN_TRIPLE}/release/libismc_nn_c.a")
add_custom_target(ismc_nn_cargo
    COMMAND ${CMAKE_COMMAND} -E env CARGO_TARGET_THUMBV7EM_NONE_EABIHF_RUSTFLAGS=-Ctarget-cpu=cortex-m4
            cargo build -p ismc-nn-c --release --target ${ISMC_NN_TRIPLE}
            --target-dir "${ISMC_NN_TARGET_DIR}"
    WORKING_DIRECTORY "${ISMC_NN_ROOT}"
    BYPRODUCTS "${ISMC_NN_LIB}")
add_library(ismc_nn STATIC IMPORTED)
set_target_properties(ismc_nn PROPERTIES
    IMPORTED_LOCATION "${ISMC_NN_LIB}"
    INTERFACE_INCLUDE_DIRECTORIES "${ISMC_NN_ROOT}/crates/ismc-nn-c/include")
add_dependencies(ismc_nn ismc_nn_cargo)
# ---

set(DEMO "${CMAKE_CURRENT_LIST_DIR}/../..")
add_executable(app.elf ../app.c "${DEMO}/startup_m4.c")
target_compile_options(app.elf PRIVATE -std=c99 -Wall -Wextra -Werror -pedantic)
target_link_options(app.elf PRIVATE "-T${DEMO}/mps2-an386.ld")
target_link_libraries(app.elf PRIVATE ismc_nn m)
