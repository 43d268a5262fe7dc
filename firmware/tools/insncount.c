/* A QEMU TCG plugin (plugin API v1, QEMU 7.2) that counts the guest instructions executed and
 * prints "insns: N" when the guest exits. The plugin API it uses is declared in qemu_plugin_api.h,
 * so that it builds without QEMU's headers.
 *
 * Build:  gcc -shared -fPIC -O2 -o insncount.so insncount.c
 * Run:    qemu-system-arm ... -plugin ./insncount.so -d plugin -kernel firmware.elf
 *         (-d plugin sends the plugin's output to QEMU's log, stderr unless -D FILE)
 *
 * The count is per translation block: each block adds its instruction count when it starts, so
 * a block left early by an exception counts whole. */
#include <stdint.h>
#include <stdio.h>
#include <stddef.h>
#include <inttypes.h>

#include "qemu_plugin_api.h"

__attribute__((visibility("default"))) int qemu_plugin_version = 1;

static uint64_t insn_count;

static void tb_trans(qemu_plugin_id_t id, struct qemu_plugin_tb *tb) {
    (void)id;
    qemu_plugin_register_vcpu_tb_exec_inline(tb, QEMU_PLUGIN_INLINE_ADD_U64, &insn_count,
                                             qemu_plugin_tb_n_insns(tb));
}

static void at_exit(qemu_plugin_id_t id, void *p) {
    (void)id; (void)p;
    char buf[64];
    snprintf(buf, sizeof buf, "insns: %" PRIu64 "\n", insn_count);
    qemu_plugin_outs(buf);
}

__attribute__((visibility("default")))
int qemu_plugin_install(qemu_plugin_id_t id, const qemu_info_t *info, int argc, char **argv) {
    (void)info; (void)argc; (void)argv;
    qemu_plugin_register_vcpu_tb_trans_cb(id, tb_trans);
    qemu_plugin_register_atexit_cb(id, at_exit, NULL);
    return 0;
}
