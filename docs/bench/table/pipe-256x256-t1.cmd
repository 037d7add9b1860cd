build/app/vcnav-cli bench phantom:pipe --size 256x256 --threads 1 --modes prc,dfb,leap,oracle,vtk --repeat 3 --frames 0:60 --json /tmp/t2/pipe-256x256-t1.json
