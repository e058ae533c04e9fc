apiVersion: v1
kind: Service
metadata:
  name: debrisd
  labels: {app: debrisd}
spec:
  selector: {app: debrisd}
  ports:
    - {name: grpc, port: 50051, targetPort: grpc}
    - {name: metrics, port: 9464, targetPort: metrics}
