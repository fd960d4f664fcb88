set terminal pngcairo size 1000,760 font 'Sans,11'
set grid
set output 'docs/results/ibvs-baseline/gate_paths.png'
set title 'Gate reaching: PCVPC (solid) vs IBVS (dashed), top view'
set xlabel 'x_W [m]'
set ylabel 'y_W [m]'
set size ratio -1
set key outside right
set arrow from 6,-1 to 6,1 nohead lw 4 lc rgb 'black'
plot 'docs/results/ibvs-baseline/track_gate_start1_pcvpc.dat' u 2:3 w l lw 2 lc 1 t 'pcvpc start 1', 'docs/results/ibvs-baseline/track_gate_start1_ibvs.dat' u 2:3 w l lw 2 dt 2 lc 1 t 'ibvs start 1', 'docs/results/ibvs-baseline/track_gate_start2_pcvpc.dat' u 2:3 w l lw 2 lc 2 t 'pcvpc start 2', 'docs/results/ibvs-baseline/track_gate_start2_ibvs.dat' u 2:3 w l lw 2 dt 2 lc 2 t 'ibvs start 2', 'docs/results/ibvs-baseline/track_gate_start3_pcvpc.dat' u 2:3 w l lw 2 lc 3 t 'pcvpc start 3', 'docs/results/ibvs-baseline/track_gate_start3_ibvs.dat' u 2:3 w l lw 2 dt 2 lc 3 t 'ibvs start 3', 'docs/results/ibvs-baseline/track_gate_start4_pcvpc.dat' u 2:3 w l lw 2 lc 4 t 'pcvpc start 4', 'docs/results/ibvs-baseline/track_gate_start4_ibvs.dat' u 2:3 w l lw 2 dt 2 lc 4 t 'ibvs start 4', 'docs/results/ibvs-baseline/track_gate_start5_pcvpc.dat' u 2:3 w l lw 2 lc 5 t 'pcvpc start 5', 'docs/results/ibvs-baseline/track_gate_start5_ibvs.dat' u 2:3 w l lw 2 dt 2 lc 5 t 'ibvs start 5', '-' u 1:2 w p pt 7 ps 2 lc rgb 'red' t 'goal'
3.9 0
e
