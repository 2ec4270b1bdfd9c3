/* The cell controller called from C: the paper's cell (Table II) emulating
 * the Table I car in the virtual-vehicle mode, at 1 kHz, on a cell shaft
 * simulated here by Euler substeps, under a constant 500 N*m from the
 * powertrain for one second.
 *
 *   cc -std=c99 -O2 -I include examples/cell_loop.c \
 *      target/release/libbondcell_cellctl_c.a -lpthread -ldl -lm -o cell_loop
 */
#include <stdio.h>

#include "bondcell_cellctl.h"

int main(void)
{
    bc_cell_controller ctl; /* the caller owns the storage */
    bc_cell_config cfg;
    char why[128];
    double omega = 0.0, applied = 0.0, j, r;
    const double e = 500.0, h = 1e-5;
    int k, i;

    bc_cell_config_table_ii(&cfg);
    j = cfg.cell_inertia; /* the simulated shaft is Table II's cell */
    r = cfg.cell_loss;
    cfg.mode = BC_CELL_MODE_VIRTUAL_VEHICLE;
    cfg.kp = 0.25 * cfg.cell_inertia / cfg.period; /* Mode::virtual_vehicle's gains */
    cfg.ki = cfg.kp * cfg.kp / (4.0 * cfg.cell_inertia);
    if (bc_cell_init(&ctl, &cfg, why, sizeof why) != BC_CELL_OK) {
        fprintf(stderr, "cell controller: %s\n", why);
        return 1;
    }
    for (k = 0; k < 1000; k++) {
        bc_cell_measurement m;
        bc_cell_command cmd;
        m.speed = omega;        /* w(t_k) */
        m.shaft_torque = e;     /* the torque sensor */
        m.applied_torque = applied;
        bc_cell_step(&ctl, &m, &cmd);
        if (cmd.fault & (BC_CELL_FAULT_NON_FINITE_INPUT | BC_CELL_FAULT_OVERSPEED |
                         BC_CELL_FAULT_TORQUE_READING | BC_CELL_FAULT_NUMERIC)) {
            fprintf(stderr, "tripped: %u\n", (unsigned)cmd.fault);
            return 1;
        }
        for (i = 0; i < 100; i++) /* the cell shaft over the sample */
            omega += h * (e - r * omega - cmd.torque) / j;
        applied = cmd.torque; /* an ideal drive */
    }
    printf("speed %.17g rad/s, %.6f km/h\n", omega, 3.6 * cfg.wheel_radius * omega);
    return 0;
}
