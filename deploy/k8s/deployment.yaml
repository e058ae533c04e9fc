# One replica: the store is a single SQLite file on the volume (one writer).
# Secrets: debris-tls (tls.crt, tls.key; `kubectl create secret tls debris-tls --cert=... --key=...`)
# and debris-tokens (key `tokens`; `kubectl create secret generic debris-tokens --from-file=tokens`).
apiVersion: apps/v1
kind: Deployment
metadata:
  name: debrisd
  labels: {app: debrisd}
spec:
  replicas: 1
  strategy: {type: Recreate}
  selector:
    matchLabels: {app: debrisd}
  template:
    metadata:
      labels: {app: debrisd}
    spec:
      securityContext:
        runAsNonRoot: true
        runAsUser: 10001
        fsGroup: 10001
      terminationGracePeriodSeconds: 30
      containers:
        - name: debrisd
          image: debris:latest
          ports:
            - {name: grpc, containerPort: 50051}
            - {name: metrics, containerPort: 9464}
          # The image's command line (TLS on 50051, tokens, metrics, JSON logs).
          securityContext:
            allowPrivilegeEscalation: false
            readOnlyRootFilesystem: true
            capabilities: {drop: [ALL]}
          # The gRPC health service on the plain loopback port, asked from inside the pod.
          readinessProbe:
            exec:
              command: [debris, --server, "127.0.0.1:50052", health]
            periodSeconds: 10
          livenessProbe:
            exec:
              command: [debris, --server, "127.0.0.1:50052", health]
            initialDelaySeconds: 10
            periodSeconds: 30
            timeoutSeconds: 5
          resources:
            requests: {cpu: "2", memory: 4Gi}
          volumeMounts:
            - {name: data, mountPath: /var/lib/debris}
            - {name: tls, mountPath: /etc/debris/tls, readOnly: true}
            - {name: tokens, mountPath: /etc/debris/tokens, subPath: tokens, readOnly: true}
            - {name: tmp, mountPath: /tmp}
      volumes:
        - name: data
          persistentVolumeClaim: {claimName: debris-data}
        - name: tls
          secret: {secretName: debris-tls}
        - name: tokens
          secret: {secretName: debris-tokens}
        - name: tmp
          emptyDir: {}
