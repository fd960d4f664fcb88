set terminal pngcairo size 1000,760 font 'Sans,11'
set grid
set output 'docs/results/circle-fixed-heading/image.png'
set title 'Feature track in the image'
set xlabel 's_x = x/z [-]'
set ylabel 's_y = y/z [-] (down)'
set xrange [-1.311:1.311]
set yrange [0.9832:-0.9832]
set object 1 rect from -1.192,-0.8939 to 1.192,0.8939 fs empty border lc rgb 'black'
set object 2 rect from -0.9,-0.5 to 0.9,0.5 fs empty border lc rgb 'red' dt 2
set cblabel 'time [s]'
plot 'docs/results/circle-fixed-heading/track.dat' u 5:6:1 w p pt 7 ps 0.4 lc palette notitle
