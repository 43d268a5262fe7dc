/* A QEMU TCG plugin (plugin API v1, QEMU 7.2) that counts, for every translation block, how
 * often it ran, and prints one line per block when the guest exits:
 *
 *     tb <start address, hex> <instructions in the block> <times executed>
 *
 * so that instructions can be added up per function (measure.sh does, with the ELF's symbols).
 * The plugin API it uses is declared in qemu_plugin_api.h, so that it builds without QEMU's
 * headers.
 *
 * Build:  gcc -shared -fPIC -O2 -o tbcount.so tbcount.c
 * Run:    qemu-system-arm ... -plugin ./tbcount.so -d plugin -D tb.log -kernel firmware.elf */
#include <inttypes.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>

#include "qemu_plugin_api.h"

__attribute__((visibility("default"))) int qemu_plugin_version = 1;

/* One record per translation (a block translated again gets a second record: the lines are
 * to be added up by address). Records are never freed or moved: QEMU adds to their counters. */
struct block {
    uint64_t vaddr, insns, execs;
    struct block *next;
};

static struct block *blocks;

static void tb_trans(qemu_plugin_id_t id, struct qemu_plugin_tb *tb) {
    (void)id;
    struct block *b = calloc(1, sizeof *b);
    if (b == NULL) {
        qemu_plugin_outs("tbcount: out of memory, counts incomplete\n");
        return;
    }
    b->vaddr = qemu_plugin_tb_vaddr(tb);
    b->insns = qemu_plugin_tb_n_insns(tb);
    b->next = blocks;
    blocks = b;
    qemu_plugin_register_vcpu_tb_exec_inline(tb, QEMU_PLUGIN_INLINE_ADD_U64, &b->execs, 1);
}

static void at_exit(qemu_plugin_id_t id, void *p) {
    (void)id; (void)p;
    char buf[96];
    for (const struct block *b = blocks; b != NULL; b = b->next) {
        snprintf(buf, sizeof buf, "tb %" PRIx64 " %" PRIu64 " %" PRIu64 "\n", b->vaddr, b->insns,
                 b->execs);
        qemu_plugin_outs(buf);
    }
}

__attribute__((visibility("default")))
int qemu_plugin_install(qemu_plugin_id_t id, const qemu_info_t *info, int argc, char **argv) {
    (void)info; (void)argc; (void)argv;
    qemu_plugin_register_vcpu_tb_trans_cb(id, tb_trans);
    qemu_plugin_register_atexit_cb(id, at_exit, NULL);
    return 0;
}
