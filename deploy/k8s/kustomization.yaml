# kubectl apply -k deploy/k8s     (kubectl kustomize deploy/k8s to preview)
apiVersion: kustomize.config.k8s.io/v1beta1
kind: Kustomization
namespace: eddy
resources:
  - namespace.yaml
  - service.yaml
  - statefulset.yaml
  - pdb.yaml
  - eddy-web.yaml
images:
  - name: eddy
    newName: registry.example.com/eddy/eddy   # where CI pushes the image
    newTag: "0.1.0"
