build/app/vcnav-cli bench phantom:pipe --size 512x512 --threads 1 --modes prc,dfb,leap,oracle,vtk --repeat 3 --frames 0:30 --json /tmp/t2/pipe-512x512-t1.json
