build/app/vcnav-cli bench phantom:colon --size 256x256 --threads 2 --modes prc,dfb,leap,oracle,vtk --repeat 3 --frames 0:60 --json /tmp/t2/colon-256x256-t2.json
